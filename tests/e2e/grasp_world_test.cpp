// Grasping in the real case-A world: the planned motion must not only be collision-free in the
// planner's model, the simulated parts must stay where they were until the cup picks its part.
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "tests/e2e/world_robot.h"

namespace evb::skills {
namespace {

// From this base pose (where case A seed 1 stood) the camera, 5 cm above the cup and 7.5 cm off
// its axis, came down onto the bracket's upright leg in the last 3 cm of the approach, where the
// planner used to ignore the part for every link, and shoved the bracket off the tray.
TEST(WorldGrasp, BracketIsPickedWithoutTheCameraHittingItsLeg) {
  testing::WorldRobot setup("case_a", 1, /*arm_at_look_at_table=*/true);
  sim::World* world = setup.world;
  mission::KmrRobot& robot = *setup.robot;
  setup.trial->teleportBase({0.4025, 1.0574, 0.0309});
  setup.step(0.5);
  std::map<std::string, Eigen::Vector3d> before;
  for (const sim::PartState& part : world->partStates()) before[part.id] = part.X_WO.translation();

  const sim::PartState target_state = *world->partState("l_bracket_5");
  Detection target;
  target.part_class = target_state.part_class;
  target.part_id = target_state.id;
  target.X_WO = target_state.X_WO;
  target.X_WO.translation() += Eigen::Vector3d(0.0005, 0.0034, 0.0);  // the tracker's error there
  robot.startGrasp(target);
  Progress progress = robot.armProgress();
  for (double t = 0.0; t < 20.0 && progress.isRunning(); t += 0.01) {
    setup.trial->step(0.01);
    progress = robot.armProgress();
  }
  EXPECT_EQ(progress.state, Progress::State::kSucceeded) << progress.reason;
  EXPECT_EQ(world->heldPartId().value_or("nothing"), "l_bracket_5");
  for (const sim::PartState& part : world->partStates()) {
    if (part.id == "l_bracket_5") continue;
    EXPECT_LT((part.X_WO.translation() - before[part.id]).norm(), 0.002) << part.id << " moved";
  }
}

}  // namespace
}  // namespace evb::skills
