// Every part of every shipped scenario can be grasped from at least one of the scenario's
// candidate base poses (true part poses, the arm at the LookAtTable configuration): a scenario
// that fails this can never reach 100% placed.
#include <gtest/gtest.h>

#include <string>

#include "tests/e2e/world_robot.h"

namespace evb::skills {
namespace {

class ScenarioReach : public ::testing::TestWithParam<std::string> {};

TEST_P(ScenarioReach, EveryPartHasACandidateBasePose) {
  testing::WorldRobot setup(GetParam(), 1, /*arm_at_look_at_table=*/true);
  sim::World* world = setup.world;
  mission::KmrRobot& robot = *setup.robot;
  for (const sim::PartState& part : world->partStates()) {
    Detection target;
    target.part_class = part.part_class;
    target.X_WO = part.X_WO;
    target.part_id = part.id;
    std::string from;
    for (const NamedPose& candidate : robot.candidateBasePoses()) {
      if (robot.isReachableFrom(target, candidate.pose)) from += " " + candidate.id;
    }
    EXPECT_FALSE(from.empty()) << part.id << " at (" << part.X_WO.translation().x() << ", "
                               << part.X_WO.translation().y()
                               << ") is reachable from no candidate base pose";
  }
}

INSTANTIATE_TEST_SUITE_P(Shipped, ScenarioReach, ::testing::Values("mini", "case_a", "case_b"));

}  // namespace
}  // namespace evb::skills
