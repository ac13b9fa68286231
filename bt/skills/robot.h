// The narrow facade the robot's tree nodes act through: long actions are started, then polled
// once a tick until they succeed or fail with a reason, and can be cancelled when the tree halts.
// It hides whether the robot is simulated or real (mission::KmrRobot over a RobotIo seam).
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "sim/types.h"

namespace evb::skills {

/// The state of a long action of the robot.
struct Progress {
  enum class State { kIdle, kRunning, kSucceeded, kFailed };
  State state = State::kIdle;
  std::string reason;  // why it failed ("no_path", "no_ik", "operator_gave_up", ...)

  static Progress running() { return {State::kRunning, {}}; }
  static Progress succeeded() { return {State::kSucceeded, {}}; }
  static Progress failed(std::string why) { return {State::kFailed, std::move(why)}; }
  bool isRunning() const { return state == State::kRunning; }
};

/// A named base pose of the workstation (view point or candidate grasp pose).
struct NamedPose {
  std::string id;
  sim::Pose2 pose;
};

/// What DetectObject found: the part's estimated pose in the map frame and its class.
struct Detection {
  sim::PartClass part_class = sim::PartClass::kCoverPlateA;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  std::string part_id;  // the bookkeeping name of the part the operator chose ("" if unknown)
};

/// Everything the skills may ask of the robot. One tree ticks one robot, on one thread.
class Robot {
 public:
  virtual ~Robot() = default;

  // Knowledge of the workstation (the paper's pre-recorded poses).
  virtual sim::Pose2 estimatedBasePose() const = 0;
  /// The view points from which parts of `for_class` may still be seen (all when nullopt).
  virtual std::vector<NamedPose> viewPoints(std::optional<sim::PartClass> for_class) const = 0;
  virtual std::vector<NamedPose> candidateBasePoses() const = 0;
  /// A goal id: a view point, a candidate pose or a bin id (its place pose); nullopt if unknown.
  virtual std::optional<sim::Pose2> namedBasePose(const std::string& id) const = 0;

  // Navigation (NavigateTo).
  virtual void startNavigation(const sim::Pose2& goal) = 0;
  virtual Progress navigationProgress() = 0;
  virtual void cancelNavigation() = 0;

  // Arm (LookAtTable, Grasp, Place).
  virtual void startLookAtTable() = 0;
  virtual void startGrasp(const Detection& target) = 0;
  virtual void startPlace(const std::string& bin_id) = 0;
  virtual Progress armProgress() = 0;
  virtual void cancelArm() = 0;
  /// Whether a collision-free grasp of the target exists from the current base pose estimate.
  virtual bool isReachable(const Detection& target) = 0;
  /// The same from another base pose (ComputePose ranks the candidate poses with it).
  virtual bool isReachableFrom(const Detection& target, const sim::Pose2& base) = 0;
  /// ComputePose found no base pose from which a grasp of the target exists. A robot that keeps
  /// a search state looks for another part of the class first: a neighbour in the way may be
  /// taken away later.
  virtual void partOutOfReach(const Detection& target) { (void)target; }
  /// The vacuum sensor: a part is held.
  virtual bool isHolding() const = 0;
  /// The bin for the part held (of the class the robot grasped), nullopt when nothing is held.
  virtual std::optional<std::string> binOfHeldPart() const = 0;

  // Perception (DetectObject): with `refine`, re-track a known part from the current pose
  // without the operator; otherwise ask the operator to initialise the tracker.
  virtual void startDetection(sim::PartClass part_class, const std::optional<Detection>& prior) = 0;
  virtual Progress detectionProgress() = 0;
  virtual Detection detection() const = 0;
  virtual void cancelDetection() = 0;

  /// Bookkeeping: the tree gives up the part after its attempts (the run goes on).
  virtual void giveUpPart(const std::string& part_id, sim::PartClass part_class,
                          const std::string& reason) = 0;
};

}  // namespace evb::skills
