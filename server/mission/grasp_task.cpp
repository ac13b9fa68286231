// The grasp: its plan, the steps it queues, and what the vacuum sensor decides.
#include "server/mission/grasp_task.h"

#include "server/mission/arm_executor.h"
#include "server/mission/arm_planners.h"
#include "server/mission/held_part.h"
#include "server/mission/mission_log.h"
#include "server/mission/navigation_driver.h"
#include "server/mission/part_ledger.h"
#include "server/mission/part_search.h"
#include "server/mission/robot_io.h"
#include "sim/profile.h"

namespace evb::mission {

GraspTask::GraspTask(RobotIo& io, ArmExecutor& arm, ArmPlanners& planners,
                     const NavigationDriver& nav, PartSearch& search, PartLedger& ledger,
                     HeldPart& held)
    : io_(io),
      arm_(arm),
      planners_(planners),
      nav_(nav),
      search_(search),
      ledger_(ledger),
      held_(held) {}

void GraspTask::start(const skills::Detection& target) {
  arm_.begin("grasp");
  if (io_.vacuumHolding()) {
    arm_.fail("grasp: already holding a part");
    return;
  }
  if (!target.part_id.empty()) ++ledger_.log(target.part_id).attempts;
  const sim::Pose2 base = nav_.estimate();
  const planning::GraspPlan plan = [&] {
    const sim::ProfileScope timed(sim::ProfileSection::kGraspPlanning);
    planners_.prepareScene(base);
    planning::GraspRequest request;
    request.X_WO = target.X_WO;
    request.part = planners_.partGeometry(target.part_class);
    request.part_body_id = planners_.bodyIdOf(target.part_id);
    request.q_start = io_.armJointPositions();
    return planners_.grasp().plan(request);
  }();
  const Eigen::Vector3d p = target.X_WO.translation();
  missionLog()->debug(
      "t={:.1f}s: grasp {} at ({:.4f}, {:.4f}, {:.4f}) from ({:.4f}, {:.4f}, "
      "{:.4f}); plan {}",
      io_.time(), target.part_id, p.x(), p.y(), p.z(), base.x, base.y, base.yaw,
      plan.ok() ? "ok" : plan.message);
  if (!plan.ok()) {
    arm_.fail(ArmPlanners::failureMessage("grasp", plan.failure, plan.message));
    return;
  }
  std::vector<planning::ArmSegment> after_suction;
  for (const planning::ArmSegment& segment : plan.segments) {
    if (segment.name == "to_pregrasp" || segment.name == "approach") {
      arm_.queueTrajectory(segment.trajectory);
    } else {
      after_suction.push_back(segment);
    }
  }
  arm_.queueVacuum(true);
  arm_.queueWait(0.3);
  // The vacuum sensor decides: held, lift through the retreat and to the safe pose; not held,
  // release and retreat empty, then fail so the tree tries again.
  const Eigen::Isometry3d X_EO = plan.X_EO;
  arm_.queueCall([this, X_EO, target, after_suction]() -> std::optional<std::string> {
    const std::optional<std::string> held = io_.heldPartName();
    if (!held) {
      arm_.queueVacuum(false);
      for (const planning::ArmSegment& segment : after_suction) {
        if (segment.name == "retreat") arm_.queueTrajectory(segment.trajectory);
      }
      arm_.queueCall([]() -> std::optional<std::string> {
        return std::string("grasp: suction_failed (the vacuum sensor reads no part)");
      });
      return std::nullopt;
    }
    held_.part_id = *held;
    search_.clearPart(target.X_WO, target.part_class);
    held_.part_class = target.part_class;
    held_.X_EO = X_EO;
    planners_.collision().attachPart(planners_.partGeometry(target.part_class).shapes_O, X_EO,
                                     planners_.bodyIdOf(*held));
    for (const planning::ArmSegment& segment : after_suction) {
      arm_.queueTrajectory(segment.trajectory);
    }
    arm_.queueCall([this]() -> std::optional<std::string> {
      if (!io_.vacuumHolding()) return std::string("grasp: the part was lost while lifting");
      return std::nullopt;
    });
    return std::nullopt;
  });
}

bool GraspTask::isReachableFrom(const skills::Detection& target, const sim::Pose2& base) {
  const sim::ProfileScope timed(sim::ProfileSection::kGraspPlanning);
  planners_.prepareScene(base);
  const planning::Reachability r = planners_.grasp().isReachable(
      target.X_WO, planners_.partGeometry(target.part_class), planners_.bodyIdOf(target.part_id),
      base, io_.armJointPositions());
  if (!r.reachable) {
    missionLog()->debug("{} not reachable from ({:.3f}, {:.3f}, {:.3f}): {}", target.part_id,
                        base.x, base.y, base.yaw, r.message);
  }
  return r.reachable;
}

void GraspTask::watchHeldPart() {
  if (!held_.carrying()) return;
  if (!io_.vacuumHolding()) {
    missionLog()->warn("t={:.1f}s: lost {} while carrying it", io_.time(), held_.part_id);
    ledger_.log(held_.part_id).dropped = true;
    held_.part_id.clear();
    planners_.collision().detachPart();
  }
}

}  // namespace evb::mission
