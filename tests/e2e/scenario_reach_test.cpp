// Every part of every shipped scenario can be grasped from at least one of the scenario's
// candidate base poses (true part poses, the arm at the LookAtTable configuration): a scenario
// that fails this can never reach 100% placed.
#include <gtest/gtest.h>

#include <string>

#include "bt/skills/sim_robot.h"
#include "sim/sensors.h"
#include "sim/world.h"

namespace evb::skills {
namespace {

class ScenarioReach : public ::testing::TestWithParam<std::string> {};

TEST_P(ScenarioReach, EveryPartHasACandidateBasePose) {
  auto world = sim::World::load(GetParam(), EVB_SOURCE_ROOT, 1);
  world->setArmPositions(world->scenario().look_at_table_rad);
  sim::Sensors sensors(sim::SensorsOptions::kmrIiwaDefaults());
  SimRobotOptions options;
  options.source_root = EVB_SOURCE_ROOT;
  SimRobot robot(*world, sensors, options);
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
