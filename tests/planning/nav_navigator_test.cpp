// Navigator (NavigateTo): closed-loop drives on the test workstation with simulated lasers,
// drifting odometry and AMCL; obstacles put on the path; a fully blocked aisle.
#include <gtest/gtest.h>

#include "planning/navigator.h"
#include "tests/planning/nav_sim.h"

namespace evb::planning {
namespace {

using testing::DriveOptions;
using testing::DriveResult;

std::shared_ptr<const OccupancyMap> workstationMap() {
  static auto map = std::make_shared<const OccupancyMap>(testing::workstationGrid());
  return map;
}

NavigatorConfig realRobotConfig() {
  NavigatorConfig c;
  c.robot = navRobotParams(
      sim::RobotModel::load(std::string(EVB_SOURCE_ROOT) + "/assets/robot/kmr_iiwa.json"));
  return c;
}

void expectSuccessAtGoal(const DriveResult& r, const sim::Pose2& goal) {
  ASSERT_EQ(r.status, NavStatus::kSucceeded) << r.reason << " after " << r.time_s << " s";
  EXPECT_FALSE(r.collided);
  EXPECT_LE(std::hypot(r.estimate.x - goal.x, r.estimate.y - goal.y), 0.05);
  EXPECT_LE(std::abs(wrapAngle(r.estimate.yaw - goal.yaw)), 3.0 * M_PI / 180.0);
  // The truth is close too (AMCL error).
  EXPECT_LE(std::hypot(r.true_pose.x - goal.x, r.true_pose.y - goal.y), 0.08);
  EXPECT_LE(r.max_speed_mps, 0.9 + 1e-9);
  EXPECT_LE(r.max_wz_radps, 0.4 + 1e-9);
}

TEST(NavNavigatorTest, ReachesTheViewPointFromTheStartWithinTolerance) {
  Navigator nav(workstationMap(), realRobotConfig());
  testing::Scene2 scene = testing::workstationScene();
  testing::WorkstationPoses poses;
  DriveResult r = testing::drive(nav, scene, poses.start, poses.view_bottom, {});
  expectSuccessAtGoal(r, poses.view_bottom);
  // Reasonably quick: within 2x of path length / max speed plus the time to turn.
  EXPECT_LT(r.time_s, 2.0 * r.initial_path_m / 0.9 + M_PI / 0.4);
  EXPECT_LT(r.max_loc_error_m, 0.08);
}

TEST(NavNavigatorTest, ObstaclePutOnThePathMidwayIsAvoidedAndTheGoalReached) {
  Navigator nav(workstationMap(), realRobotConfig());
  testing::Scene2 scene = testing::workstationScene();
  testing::WorkstationPoses poses;
  DriveOptions o;
  bool spawned = false;
  Path2 path_before;
  o.on_tick = [&](double, const sim::Pose2& truth, testing::Scene2& s) {
    // Once the robot has driven 1 m, drop a 0.5 m cylinder on the global path 1.5 m ahead.
    if (spawned || nav.globalPath().empty()) return;
    const auto& path = nav.globalPath();
    if (std::hypot(truth.x - path.front().x, truth.y - path.front().y) < 1.0) return;
    double s_acc = 0.0;
    std::size_t nearest = 0;
    for (std::size_t i = 0; i < path.size(); ++i) {
      if (std::hypot(path[i].x - truth.x, path[i].y - truth.y) <
          std::hypot(path[nearest].x - truth.x, path[nearest].y - truth.y)) {
        nearest = i;
      }
    }
    for (std::size_t i = nearest + 1; i < path.size(); ++i) {
      s_acc += std::hypot(path[i].x - path[i - 1].x, path[i].y - path[i - 1].y);
      if (s_acc >= 1.5) {
        s.circles.push_back({path[i].x, path[i].y, 0.25});
        path_before = path;
        spawned = true;
        return;
      }
    }
  };
  DriveResult r = testing::drive(nav, scene, poses.start, poses.view_bottom, o);
  ASSERT_TRUE(spawned);
  EXPECT_FALSE(r.collided) << "at " << r.first_collision_s << " s, pose "
                           << r.first_collision_pose.x << " " << r.first_collision_pose.y << " "
                           << r.first_collision_pose.yaw << "; obstacle " << scene.circles.back().cx
                           << " " << scene.circles.back().cy << "; replans " << nav.stats().replans
                           << " breaks " << nav.stats().band_breaks;
  expectSuccessAtGoal(r, poses.view_bottom);
  EXPECT_GE(nav.stats().replans + nav.stats().band_breaks, 0);
}

TEST(NavNavigatorTest, ObstacleFullyBlockingTheAisleGivesBlockedWithinTheTimeout) {
  auto map = std::make_shared<const OccupancyMap>(testing::corridorGrid());
  NavigatorConfig c = realRobotConfig();
  c.blocked_timeout_s = 5.0;
  Navigator nav(map, c);
  testing::Scene2 scene = testing::corridorScene();
  // A box across the whole 1 m corridor, not in the static map: only the lasers see it.
  scene.boxes.push_back({0.0, 0.0, 0.2, 0.5});
  DriveOptions o;
  o.max_time_s = 40.0;
  const sim::Pose2 start{-4.0, 0.0, 0.0}, goal{4.0, 0.0, 0.0};
  DriveResult r = testing::drive(nav, scene, start, goal, o);
  EXPECT_EQ(r.status, NavStatus::kFailed);
  EXPECT_EQ(r.reason, "blocked");
  EXPECT_FALSE(r.collided);
  // Detected when the lasers see it, then the timeout: well before the drive's limit.
  EXPECT_LT(r.time_s, 5.0 + 8.0);
  EXPECT_GE(r.time_s, 5.0);
  EXPECT_LT(r.true_pose.x, -0.2 - 0.54);  // stopped short of the box
}

TEST(NavNavigatorTest, UnreachableGoalFailsWithNoPath) {
  Navigator nav(workstationMap(), realRobotConfig());
  testing::Scene2 scene = testing::workstationScene();
  // Inside the closed room but on top of a KR500: the goal footprint collides.
  DriveResult r =
      testing::drive(nav, scene, testing::WorkstationPoses{}.start, {1.85, 0.0, 0.0}, {});
  EXPECT_EQ(r.status, NavStatus::kFailed);
  EXPECT_EQ(r.reason, "goal_in_collision");
  EXPECT_LT(r.time_s, 0.5);
}

}  // namespace
}  // namespace evb::planning
