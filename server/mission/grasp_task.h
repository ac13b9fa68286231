// Grasping a detected part (the paper's Algorithm 2): pre-grasp, approach, suction, the vacuum
// sensor's verdict, retreat and the safe pose; and the watch that notices a carried part lost.
#pragma once

#include "bt/skills/robot.h"

namespace evb::mission {

class RobotIo;
class ArmExecutor;
class ArmPlanners;
class NavigationDriver;
class PartSearch;
class PartLedger;
struct HeldPart;

/// Plans a grasp from the base pose estimate and queues it on the arm executor.
class GraspTask {
 public:
  GraspTask(RobotIo& io, ArmExecutor& arm, ArmPlanners& planners, const NavigationDriver& nav,
            PartSearch& search, PartLedger& ledger, HeldPart& held);

  void start(const skills::Detection& target);
  /// Whether a collision-free grasp of the target exists with the base at `base`.
  bool isReachableFrom(const skills::Detection& target, const sim::Pose2& base);
  /// Once per tick: the vacuum sensor tells when a carried part is lost.
  void watchHeldPart();

 private:
  RobotIo& io_;
  ArmExecutor& arm_;
  ArmPlanners& planners_;
  const NavigationDriver& nav_;
  PartSearch& search_;
  PartLedger& ledger_;
  HeldPart& held_;
};

}  // namespace evb::mission
