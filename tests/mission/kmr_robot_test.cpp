// KmrRobot on a scripted robot I/O (no World, no Sensors): what it reports to the ledger of a
// part's failed actions, and what it tells the tree about the part it carries.
#include "server/mission/kmr_robot.h"

#include <gtest/gtest.h>

#include "perception/object_model.h"
#include "server/mission/part_ledger.h"
#include "sim/robot_model.h"
#include "sim/scenario.h"
#include "tests/support/fake_robot_io.h"
#include "tests/support/floor_map.h"

namespace evb::mission {
namespace {

struct Fixture {
  sim::Scenario scenario = sim::loadScenario(sim::scenarioPath("mini", EVB_SOURCE_ROOT));
  sim::RobotModel model =
      sim::RobotModel::load(std::string(EVB_SOURCE_ROOT) + "/assets/robot/kmr_iiwa.json");
  testing::FakeRobotIo io;
  SeedStreams seeds{1};
  PartLedger ledger;
  KmrRobot robot{io, CellKnowledge{scenario, model, testing::openFloor(10.0, 0.1, /*walls=*/false)},
                 seeds, ledger, options()};

  static KmrRobotOptions options() {
    KmrRobotOptions options;
    options.models_dir = perception::defaultModelsDir(EVB_SOURCE_ROOT);
    return options;
  }
};

skills::Detection farAway(const std::string& id) {
  skills::Detection target;
  target.part_class = sim::PartClass::kBatteryModule;
  target.part_id = id;
  target.X_WO.translation() = Eigen::Vector3d(4.0, 4.0, 0.6);  // metres beyond the arm's reach
  return target;
}

TEST(KmrRobot, AFailedGraspIsNotedOnceAgainstItsPartWithTheAttemptCount) {
  Fixture f;
  f.robot.startGrasp(farAway("battery_module_1"));
  f.robot.update();
  const skills::Progress first = f.robot.armProgress();
  ASSERT_EQ(first.state, skills::Progress::State::kFailed);
  EXPECT_EQ(first.reason.rfind("grasp: ", 0), 0u) << first.reason;
  f.robot.armProgress();  // polled again: noted once
  const PartLog& log = f.ledger.logs().at("battery_module_1");
  EXPECT_EQ(log.attempts, 1);
  EXPECT_EQ(log.last_failure, first.reason);
  EXPECT_EQ(log.last_failure_attempt, 1);

  f.robot.startGrasp(farAway("battery_module_1"));
  f.robot.armProgress();
  EXPECT_EQ(f.ledger.logs().at("battery_module_1").last_failure_attempt, 2);
}

TEST(KmrRobot, AGivenUpPartKeepsTheTreesReasonAndLaterFailuresAreNotItsOwn) {
  Fixture f;
  f.robot.startGrasp(farAway("battery_module_1"));
  f.robot.armProgress();
  f.robot.giveUpPart("battery_module_1", sim::PartClass::kBatteryModule, "Grasp: no way");
  const PartLog& log = f.ledger.logs().at("battery_module_1");
  EXPECT_TRUE(log.given_up);
  EXPECT_EQ(log.give_up_reason, "Grasp: no way");
  // A drive that fails now belongs to no part.
  f.robot.startNavigation({100.0, 100.0, 0.0});  // off the map: the drive fails
  for (int i = 0; i < 20 && f.robot.navigationProgress().isRunning(); ++i) {
    f.io.advance(0.01);
    f.robot.update();
  }
  EXPECT_EQ(f.robot.navigationProgress().state, skills::Progress::State::kFailed);
  EXPECT_EQ(f.ledger.logs().at("battery_module_1").last_failure.rfind("grasp: ", 0), 0u);
}

TEST(KmrRobot, NothingIsCarriedWhenTheVacuumSensorReadsNoPart) {
  Fixture f;
  EXPECT_FALSE(f.robot.isHolding());
  EXPECT_FALSE(f.robot.binOfHeldPart().has_value());
  f.io.setVacuumHolding(true);  // something on the cup, but not a part the robot grasped
  EXPECT_TRUE(f.robot.isHolding());
  EXPECT_FALSE(f.robot.binOfHeldPart().has_value());
  f.robot.startPlace("bin_battery_module");
  EXPECT_EQ(f.robot.armProgress().state, skills::Progress::State::kFailed);
}

}  // namespace
}  // namespace evb::mission
