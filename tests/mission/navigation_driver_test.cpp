// NavigationDriver on a scripted robot (no World, no Sensors): the laser rate, the drive's
// listener, its timeout, and a drive on a free floor where the fake base follows the commands.
#include "server/mission/navigation_driver.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/fake_robot_io.h"
#include "tests/support/floor_map.h"

namespace evb::mission {
namespace {

struct Drive {
  testing::FakeRobotIo io;
  NavigationDriver driver;

  explicit Drive(NavigationDriverOptions options = {})
      : driver(io, testing::openFloor(12.0, 0.05, /*walls=*/true), planning::NavigatorConfig{},
               options) {
    driver.relocalise({0.0, 0.0, 0.0}, 0.01, 0.005);
  }

  // One 10 ms control tick; with `follow`, the fake base moves as commanded (odometry exact).
  void tick(bool follow) {
    io.advance(0.01);
    driver.update();
    if (!follow || !io.lastBaseTwist()) return;
    const sim::BaseTwist v = *io.lastBaseTwist();
    sim::Pose2 p = io.odometry();
    p.x += 0.01 * (std::cos(p.yaw) * v.vx - std::sin(p.yaw) * v.vy);
    p.y += 0.01 * (std::sin(p.yaw) * v.vx + std::cos(p.yaw) * v.vy);
    p.yaw += 0.01 * v.wz;
    io.setOdometry(p);
  }
};

TEST(NavigationDriver, ScansTheLasersAtTheirRateNotEveryTick) {
  Drive drive;
  for (int i = 0; i < 100; ++i) drive.tick(false);  // 1 s of control ticks
  // 12.5 Hz: one sweep every 80 ms, the first at once.
  EXPECT_GE(drive.io.scanCalls(), 12);
  EXPECT_LE(drive.io.scanCalls(), 13);
  EXPECT_EQ(drive.io.baseCommands(), 100);  // but the base is commanded on every tick
}

TEST(NavigationDriver, TellsItsListenerOfEachDriveOnceItsFirstPlanExists) {
  Drive drive;
  std::vector<sim::Pose2> goals;
  drive.driver.setDrivePlannedListener(
      [&](const sim::Pose2& goal, const sim::Pose2&, const planning::Path2& path) {
        EXPECT_FALSE(path.empty());
        goals.push_back(goal);
      });
  drive.driver.start({2.0, 1.0, 0.0});
  for (int i = 0; i < 50; ++i) drive.tick(false);
  ASSERT_EQ(goals.size(), 1u);
  EXPECT_DOUBLE_EQ(goals[0].x, 2.0);
  drive.driver.start({-2.0, 1.0, 0.0});
  for (int i = 0; i < 50; ++i) drive.tick(false);
  ASSERT_EQ(goals.size(), 2u);
  EXPECT_DOUBLE_EQ(goals[1].x, -2.0);
}

TEST(NavigationDriver, ADriveThatOutlastsItsTimeoutFailsWithTheReason) {
  NavigationDriverOptions options;
  options.navigation_timeout_s = 1.0;
  Drive drive(options);
  drive.driver.start({4.0, 0.0, 0.0});
  for (int i = 0; i < 90; ++i) drive.tick(false);  // the base does not move
  EXPECT_TRUE(drive.driver.progress().isRunning());
  for (int i = 0; i < 20; ++i) drive.tick(false);
  EXPECT_EQ(drive.driver.progress().state, skills::Progress::State::kFailed);
  EXPECT_EQ(drive.driver.progress().reason, "navigation_timeout");
  EXPECT_FALSE(drive.driver.driving());
}

TEST(NavigationDriver, ReachesAGoalOnAFreeFloorWhenTheBaseFollowsItsCommands) {
  Drive drive;
  const sim::Pose2 goal{1.5, 0.5, 0.3};
  drive.driver.start(goal);
  for (int i = 0; i < 3000 && drive.driver.progress().isRunning(); ++i) drive.tick(true);
  ASSERT_EQ(drive.driver.progress().state, skills::Progress::State::kSucceeded)
      << drive.driver.progress().reason;
  const sim::Pose2 here = drive.io.odometry();
  EXPECT_LT(std::hypot(here.x - goal.x, here.y - goal.y), 0.08);
  EXPECT_LT(std::abs(planning::wrapAngle(here.yaw - goal.yaw)), 0.06);
  // Cancelling afterwards leaves the driver idle.
  drive.driver.cancel();
  EXPECT_EQ(drive.driver.progress().state, skills::Progress::State::kIdle);
}

}  // namespace
}  // namespace evb::mission
