// KmrRobot: the Robot the tree's skills act through, for the KMR iiwa, over any RobotIo. It
// localises and drives with the navigator, plans the arm with OMPL/FCL, searches the tray with
// its depth camera and tracks parts with the ViSP tracker, initialised at the operator desk.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bt/skills/robot.h"
#include "server/mission/arm_executor.h"
#include "server/mission/arm_planners.h"
#include "server/mission/detection_driver.h"
#include "server/mission/grasp_task.h"
#include "server/mission/held_part.h"
#include "server/mission/navigation_driver.h"
#include "server/mission/operator_mode.h"
#include "server/mission/part_search.h"
#include "server/mission/place_task.h"
#include "server/mission/seed_streams.h"

namespace evb::perception {
class Tracker;
}

namespace evb::mission {

class PartLedger;

struct KmrRobotOptions {
  std::string models_dir;        // the tracker's CAD models (assets/models)
  int max_operator_answers = 5;  // answers per detection before DetectObject fails
  // Who initialises the tracker: the robot itself first (none, sim, assist) or a person only (web).
  OperatorMode operator_mode = OperatorMode::kSim;
  double arm_plan_time_limit_s = 60.0;  // a guard only (see ArmPlannersOptions)
  NavigationDriverOptions navigation;
};

/// What the robot knows of its cell before it starts, as the paper pre-records it: the scenario
/// (tray, bins, view points, candidate base poses, the viewing configuration), its own model and
/// the occupancy map of a survey.
struct CellKnowledge {
  const sim::Scenario& scenario;
  const sim::RobotModel& robot;
  std::shared_ptr<const planning::OccupancyMap> map;
  // A finer survey of the same scene for localisation only; null: `map`.
  std::shared_ptr<const planning::OccupancyMap> localisation_map = nullptr;
};

class KmrRobot final : public skills::Robot {
 public:
  /// The io, the knowledge's scenario and robot model, and the ledger must outlive the robot.
  /// Localisation starts at the scenario's start pose.
  KmrRobot(RobotIo& io, const CellKnowledge& cell, const SeedStreams& seeds, PartLedger& ledger,
           KmrRobotOptions options);
  ~KmrRobot() override;
  KmrRobot(const KmrRobot&) = delete;
  KmrRobot& operator=(const KmrRobot&) = delete;

  /// One control tick: the drive, the arm's steps, the vacuum watch.
  void update();

  // skills::Robot
  sim::Pose2 estimatedBasePose() const override { return navigation_.estimate(); }
  std::vector<skills::NamedPose> viewPoints(std::optional<sim::PartClass> for_class) const override;
  std::vector<skills::NamedPose> candidateBasePoses() const override;
  std::optional<sim::Pose2> namedBasePose(const std::string& id) const override;
  void startNavigation(const sim::Pose2& goal) override;
  skills::Progress navigationProgress() override;
  void cancelNavigation() override { navigation_.cancel(); }
  void startLookAtTable() override;
  void startGrasp(const skills::Detection& target) override;
  void startPlace(const std::string& bin_id) override;
  skills::Progress armProgress() override;
  void cancelArm() override { arm_.cancel(); }
  bool isReachable(const skills::Detection& target) override;
  bool isReachableFrom(const skills::Detection& target, const sim::Pose2& base) override;
  void partOutOfReach(const skills::Detection& target) override;
  bool isHolding() const override;
  std::optional<std::string> binOfHeldPart() const override;
  void startDetection(sim::PartClass part_class,
                      const std::optional<skills::Detection>& prior) override;
  skills::Progress detectionProgress() override;
  skills::Detection detection() const override { return detection_.detection(); }
  void cancelDetection() override { detection_.cancel(); }
  void giveUpPart(const std::string& part_id, sim::PartClass part_class,
                  const std::string& reason) override;

  /// Re-localises at a known pose (after the base was put there).
  void relocalise(const sim::Pose2& pose, double sigma_xy_m, double sigma_yaw_rad);

  OperatorDesk& desk() { return detection_.desk(); }
  const OperatorDesk& desk() const { return detection_.desk(); }
  NavigationDriver& navigation() { return navigation_; }
  const NavigationDriver& navigation() const { return navigation_; }
  const DetectionDriver& detectionDriver() const { return detection_; }
  const ArmExecutor& armExecutor() const { return arm_; }
  const perception::Tracker& tracker() const { return *tracker_; }
  /// "navigating", the arm's activity, "waiting for the operator" or "idle".
  std::string currentActivity() const;
  /// Parts of a class the robot is done with, by its own account: released over their bin or
  /// given up (a tree that replaces the running one collects the rest).
  int partsDone(sim::PartClass part_class) const;

 private:
  // The report's account of why a part failed: each failed action is noted once against the
  // part the robot is working on (the one it detected or grasped last, until it is placed).
  struct Attribution {
    std::string part_id;
    bool navigation_noted = false, arm_noted = false, detection_noted = false;
    bool refining = false;  // the detection running re-tracks the current part
  };
  skills::Progress noted(skills::Progress progress, bool& noted, const std::string& prefix);

  RobotIo& io_;
  const sim::Scenario& scenario_;
  PartLedger& ledger_;
  ArmPlanners planners_;
  std::unique_ptr<perception::Tracker> tracker_;
  NavigationDriver navigation_;
  ArmExecutor arm_;
  HeldPart held_;
  mutable PartSearch search_;  // ranking the view points may start a class's search over
  GraspTask grasp_;
  PlaceTask place_;
  DetectionDriver detection_;
  Attribution attribution_;
  std::optional<sim::PartClass> placing_class_;  // the class of the bin of the place running
  // The robot's own account of the part it works on: detected, not yet placed.
  std::optional<skills::Detection> working_on_;
  std::map<sim::PartClass, int> parts_done_;
};

}  // namespace evb::mission
