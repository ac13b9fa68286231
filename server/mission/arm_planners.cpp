// The mission's arm planners.
#include "server/mission/arm_planners.h"

#include "server/mission/robot_io.h"
#include "sim/profile.h"

namespace evb::mission {
namespace {

planning::GraspOptions graspOptions(const SeedStreams& seeds, const ArmPlannersOptions& options) {
  planning::GraspOptions grasp;
  grasp.time_limit_s = options.plan_time_limit_s;
  grasp.seed = seeds.seed(SeedStream::kArmPlanners);
  return grasp;
}

}  // namespace

ArmPlanners::ArmPlanners(RobotIo& io, const sim::RobotModel& robot, const std::string& catalog_file,
                         const SeedStreams& seeds, ArmPlannersOptions options)
    : io_(io),
      seeds_(seeds),
      options_(options),
      kinematics_(robot),
      collision_(kinematics_),
      planner_(collision_),
      timing_(kinematics_.limits()),
      part_geometries_(planning::loadPartGeometries(catalog_file)),
      grasp_planner_(collision_, graspOptions(seeds, options)),
      place_planner_(collision_, graspOptions(seeds, options)) {}

void ArmPlanners::prepareScene(const sim::Pose2& base) {
  collision_.setScene(io_.workspaceGeometry());
  collision_.setBasePose(base);
}

int ArmPlanners::bodyIdOf(const std::string& name) {
  if (name.empty()) return -1;
  for (const sim::SceneBody& body : io_.workspaceGeometry().bodies) {
    if (body.name == name) return body.id;
  }
  return -1;
}

std::optional<sim::JointTrajectory> ArmPlanners::planTo(const sim::ArmConfig& goal,
                                                        const sim::Pose2& base,
                                                        const std::string& what,
                                                        std::string* failure,
                                                        const std::vector<int>& ignored_body_ids,
                                                        planning::ArmFailure* failure_kind) {
  const sim::ProfileScope timed(sim::ProfileSection::kArmMotionPlanning);
  prepareScene(base);
  planning::ArmPlanRequest request;
  request.start = io_.armJointPositions();
  request.goal = goal;
  request.time_limit_s = options_.plan_time_limit_s;
  request.seed = seeds_.seed(SeedStream::kArmPlans, ++plans_);
  request.check.ignored_body_ids = ignored_body_ids;
  const planning::ArmPlanResult result = planner_.plan(request);
  if (failure_kind != nullptr) *failure_kind = result.failure;
  if (!result.ok()) {
    if (failure != nullptr) *failure = failureMessage(what, result.failure, result.message);
    return std::nullopt;
  }
  return timing_.time(result.path);
}

std::string ArmPlanners::failureMessage(const std::string& what, planning::ArmFailure failure,
                                        const std::string& message) {
  return what + ": " + std::string(planning::toString(failure)) +
         (message.empty() ? "" : " (" + message + ")");
}

}  // namespace evb::mission
