// SimRobot: the Robot facade over the simulated KMR iiwa. It reads the robot's own sensors
// (odometry, lasers, camera, joint encoders, vacuum sensor) from the World, localises and navigates
// with planning::Navigator, plans the arm with OMPL/FCL, tracks parts with the ViSP tracker, and
// routes the tracker's initialisation to an operator (a person through the server, or the simulated
// one).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bt/skills/robot.h"
#include "sim/types.h"

namespace evb::sim {
class World;
class Sensors;
}  // namespace evb::sim
namespace evb::planning {
class Navigator;
}

namespace evb::skills {

struct SimRobotOptions {
  std::string source_root;  // repository root (assets/)
  std::uint64_t seed = 1;
  bool auto_operator = true;                // the simulated operator answers every request
  double operator_fault_probability = 0.0;  // it answers wrongly with this probability
  double operator_pixel_sigma_px = 2.0;
  double operator_reaction_time_s = 8.0;  // charged to the run (sim time) per answer
  int max_operator_answers = 5;           // answers per detection before DetectObject fails
  double laser_period_s = 0.08;           // 12.5 Hz
  double arm_plan_time_limit_s = 5.0;     // a guard: plans end on their collision-check budget
  double navigation_timeout_s = 120.0;    // a drive still going after this long fails
};

/// A click of the operator, pixels (u right, v down).
struct ClickPoint {
  double u = 0.0;
  double v = 0.0;
};

/// A pending request for the operator (what the web page shows).
struct OperatorRequestInfo {
  std::uint64_t request_id = 0;
  std::uint64_t frame_number = 0;
  sim::PartClass part_class = sim::PartClass::kCoverPlateA;
  std::vector<std::string> point_labels;
  std::string picture_path;  // PNG of the class with its points marked
  std::optional<std::string> last_rejection;
  bool awaiting_acceptance = false;  // the tracked pose waits for Accept / Retry
};

/// The tracker's answer to the operator's clicks.
struct OperatorTracking {
  bool accepted = false;
  std::string rejection_reason;
  Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  double projection_error = 0.0;
  double valid_edge_share = 0.0;
  std::vector<std::uint8_t> overlay_png;
};

/// What the robot did with each part, for the report (outcomes are judged from ground truth at
/// the end by the run, this is the robot's own account).
struct PartLog {
  int attempts = 0;  // grasp attempts
  int detections = 0;
  bool given_up = false;
  std::string give_up_reason;
  double first_request_time_s = -1.0;
  double release_time_s = -1.0;
  bool dropped = false;  // lost while carrying
};

/// Thrown by the operator calls when the request's state does not allow them (no request,
/// stale frame, nothing to accept).
struct OperatorStateError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class SimRobot final : public Robot {
 public:
  /// The world and sensors must outlive the robot. Builds the occupancy map from the world's
  /// static scene and initialises localisation at the scenario's start pose.
  SimRobot(sim::World& world, sim::Sensors& sensors, SimRobotOptions options);
  ~SimRobot() override;
  SimRobot(const SimRobot&) = delete;
  SimRobot& operator=(const SimRobot&) = delete;

  /// One control tick, after the world stepped dt_s: sensors at their rates, localisation,
  /// navigation and arm commands, operator answers due.
  void update(double dt_s);

  // Robot
  sim::Pose2 estimatedBasePose() const override;
  std::vector<NamedPose> viewPoints(std::optional<sim::PartClass> for_class) const override;
  std::vector<NamedPose> candidateBasePoses() const override;
  std::optional<sim::Pose2> namedBasePose(const std::string& id) const override;
  void startNavigation(const sim::Pose2& goal) override;
  Progress navigationProgress() override;
  void cancelNavigation() override;
  void startLookAtTable() override;
  void startGrasp(const Detection& target) override;
  void startPlace(const std::string& bin_id) override;
  Progress armProgress() override;
  void cancelArm() override;
  bool isReachable(const Detection& target) override;
  bool isReachableFrom(const Detection& target, const sim::Pose2& base) override;
  bool isHolding() const override;
  std::optional<std::string> binOfHeldPart() const override;
  void startDetection(sim::PartClass part_class, const std::optional<Detection>& prior) override;
  Progress detectionProgress() override;
  Detection detection() const override;
  void cancelDetection() override;
  void giveUpPart(const std::string& part_id, sim::PartClass part_class,
                  const std::string& reason) override;

  // The operator (called on the run thread; the run routes HTTP requests to it).
  std::optional<OperatorRequestInfo> operatorRequest() const;
  /// Tracks the clicks on the request's frame. Throws OperatorStateError (no request, stale
  /// frame) or std::invalid_argument (the clicks are unusable: count, NaN, outside the image).
  OperatorTracking submitOperatorPoints(std::uint64_t frame_number,
                                        const std::vector<ClickPoint>& points);
  /// Accepts the pose of the last accepted tracking; DetectObject succeeds with it.
  void acceptOperatorResult();
  /// Lets the simulated operator answer the pending request now.
  void answerOperatorAutomatically();

  /// Puts the base at `pose` at once and re-localises there (for tests and setup, as
  /// World::setBasePose).
  void teleportBase(const sim::Pose2& pose);

  // Observability (read on the run thread to build snapshots).
  const sim::RgbdFrame* lastCameraFrame() const;
  const std::vector<sim::LaserScan>& lastScans() const;
  const planning::Navigator& navigator() const;
  double operatorTimeS() const;
  int operatorRequests() const;
  int operatorRejections() const;
  /// Wrong answers the simulated operator gave (faults injected), and how many of them the
  /// tracker's quality gate accepted: 0 when every wrong answer was caught and asked again.
  int operatorFaults() const;
  int operatorFaultsAccepted() const;
  /// Searches the robot's depth image ended without asking the operator (nothing in view of the
  /// class's size and height).
  int searchesEndedByDepth() const;
  const std::map<std::string, PartLog>& partLogs() const;
  /// Attempts of parts the robot could not name are counted here per class.
  std::string currentActivity() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace evb::skills
