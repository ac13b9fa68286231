// The arm's planners as the mission uses them: kinematics, the collision model of the cell, the
// free-space planner with its timing, and the grasp and place planners, with one seed per plan.
#pragma once

#include <map>
#include <optional>
#include <string>

#include "planning/arm_planner.h"
#include "planning/collision_model.h"
#include "planning/grasp_planner.h"
#include "planning/kinematics.h"
#include "planning/part_geometry.h"
#include "planning/place_planner.h"
#include "planning/trajectory_timing.h"
#include "server/mission/seed_streams.h"

namespace evb::mission {

class RobotIo;

struct ArmPlannersOptions {
  // A guard only: plans end on their collision-check budget (about 1 s here). Generous, so that a
  // loaded machine (a campaign, a build beside it) cannot end a search early and change the run.
  double plan_time_limit_s = 60.0;
};

/// Owns the planners; each query first puts the cell model and the base where the robot
/// believes they are. One thread uses it.
class ArmPlanners {
 public:
  ArmPlanners(RobotIo& io, const sim::RobotModel& robot, const std::string& catalog_file,
              const SeedStreams& seeds, ArmPlannersOptions options);

  /// The planners check against the cell model with the base at `base` from now on.
  void prepareScene(const sim::Pose2& base);
  /// The id of a body of the cell model by name (-1 when unknown or empty).
  int bodyIdOf(const std::string& name);

  /// A timed collision-free motion from the current arm configuration to `goal`, the base at
  /// `base`; the failure as "what: reason (details)" otherwise.
  std::optional<sim::JointTrajectory> planTo(const sim::ArmConfig& goal, const sim::Pose2& base,
                                             const std::string& what, std::string* failure,
                                             const std::vector<int>& ignored_body_ids = {},
                                             planning::ArmFailure* failure_kind = nullptr);

  /// "what: reason (details)" for a planner's failure.
  static std::string failureMessage(const std::string& what, planning::ArmFailure failure,
                                    const std::string& message);

  const planning::Kinematics& kinematics() const { return kinematics_; }
  planning::CollisionModel& collision() { return collision_; }
  planning::GraspPlanner& grasp() { return grasp_planner_; }
  planning::PlacePlanner& place() { return place_planner_; }
  const planning::PartGeometry& partGeometry(sim::PartClass part_class) const {
    return part_geometries_.at(part_class);
  }

 private:
  RobotIo& io_;
  const SeedStreams& seeds_;
  ArmPlannersOptions options_;
  planning::Kinematics kinematics_;
  planning::CollisionModel collision_;
  planning::ArmPlanner planner_;
  planning::TrajectoryTiming timing_;
  std::map<sim::PartClass, planning::PartGeometry> part_geometries_;
  planning::GraspPlanner grasp_planner_;
  planning::PlacePlanner place_planner_;
  std::uint64_t plans_ = 0;
};

}  // namespace evb::mission
