// A*: footprint-safe paths on the workstation map, start in the inflated zone, failures.
#include "planning/astar.h"

#include <gtest/gtest.h>

#include "tests/planning/nav_sim.h"

namespace evb::planning {
namespace {

// Every pose of the path, and points between them, keep the real rectangle off lethal cells
// (checked against the true geometry, not only the grid).
void expectFootprintSafe(const Costmap& cm, const Path2& path, const testing::Scene2& scene) {
  ASSERT_GE(path.size(), 2u);
  for (std::size_t i = 0; i < path.size(); ++i) {
    ASSERT_FALSE(cm.footprintCollides(path[i])) << "pose " << i;
    ASSERT_FALSE(scene.collides(path[i], cm.config().footprint)) << "pose " << i;
    if (i > 0) {
      const double step = std::hypot(path[i].x - path[i - 1].x, path[i].y - path[i - 1].y);
      ASSERT_LE(step, 0.051);
    }
  }
}

TEST(AStarTest, PathsBetweenAllNamedPosesKeepTheFootprintOutOfLethalCells) {
  auto map = std::make_shared<OccupancyMap>(testing::workstationGrid());
  Costmap cm(map);
  AStar astar;

  testing::WorkstationPoses poses;
  const testing::Scene2 scene = testing::workstationScene();
  std::vector<sim::Pose2> all = poses.all();
  all.insert(all.begin(), poses.start);
  // From the start to every pose, and around the list (each side, each bin, both directions).
  for (std::size_t a = 0; a < all.size(); ++a) {
    for (std::size_t b : {std::size_t{0}, (a + 1) % all.size(), (a + 3) % all.size()}) {
      if (a == b) continue;
      PlanResult r = astar.plan(cm, all[a], all[b]);
      ASSERT_TRUE(r.ok) << a << " -> " << b << ": " << r.reason;
      expectFootprintSafe(cm, r.path, scene);
      EXPECT_NEAR(r.path.front().x, all[a].x, 1e-9);
      EXPECT_NEAR(r.path.back().y, all[b].y, 1e-9);
      EXPECT_NEAR(r.path.back().yaw, all[b].yaw, 1e-9);
      // No absurd detours: the longest route (top side to a bottom bin) is ~13 m.
      const double straight = std::hypot(all[b].x - all[a].x, all[b].y - all[a].y);
      EXPECT_LT(r.length_m, 2.5 * straight + 4.0) << a << " -> " << b;
    }
  }
}

TEST(AStarTest, ViewPointToOtherSideGoesAroundTheTableAndIsFast) {
  auto map = std::make_shared<OccupancyMap>(testing::workstationGrid());
  Costmap cm(map);
  AStar astar;
  testing::WorkstationPoses poses;
  // How fast is the nav benchmark's figure (astar_plan_ms), not a wall-clock assertion here.
  PlanResult r = astar.plan(cm, poses.view_top, poses.view_bottom);
  ASSERT_TRUE(r.ok) << r.reason;
  // Around a KR500 (|x| > 2.35 somewhere) since the table and robots block the middle.
  double max_abs_x = 0.0;
  for (const auto& p : r.path) max_abs_x = std::max(max_abs_x, std::abs(p.x));
  EXPECT_GT(max_abs_x, 2.35);
}

TEST(AStarTest, GoalInCollisionAndUnreachableGoalFailWithReasons) {
  auto map = std::make_shared<OccupancyMap>(testing::workstationGrid());
  Costmap cm(map);
  AStar astar;
  testing::WorkstationPoses poses;
  PlanResult r = astar.plan(cm, poses.start, {0.0, 0.8, 0.0});  // overlaps the table
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.reason, "goal_in_collision");
  // Turned across the bin aisle the footprint does not fit either.
  r = astar.plan(cm, poses.start, {poses.view_top.x, poses.view_top.y, M_PI / 2});
  EXPECT_EQ(r.reason, "goal_in_collision");
  // Enclose the goal with marked obstacles: no path.
  for (double a = 0; a < 2 * M_PI; a += 0.01)
    cm.markObstacle(-3.0 + 0.9 * std::cos(a), 2.4 + 0.9 * std::sin(a));
  cm.refresh();
  r = astar.plan(cm, poses.start, {-3.0, 2.4, 0.0});
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.reason, "no_path");
  r = astar.plan(cm, poses.start, {20.0, 0.0, 0.0});
  EXPECT_EQ(r.reason, "goal_out_of_map");
}

TEST(AStarTest, StartDeepInTheInflatedZoneStillPlans) {
  auto map = std::make_shared<OccupancyMap>(testing::workstationGrid());
  Costmap cm(map);
  AStar astar;
  // 0.37 m from the wall at y = 3.5 along the base's long axis: deep in the inflated zone (high
  // cost) and the footprint still fits; the planner must leave sensibly, not refuse.
  const sim::Pose2 start{0.0, 3.5 - 0.37, 0.0};
  ASSERT_FALSE(cm.footprintCollides(start));
  ASSERT_GE(cm.costAt(start.x, start.y), 150);
  PlanResult r = astar.plan(cm, start, testing::WorkstationPoses{}.start);
  ASSERT_TRUE(r.ok) << r.reason;
  expectFootprintSafe(cm, r.path, testing::workstationScene());
}

}  // namespace
}  // namespace evb::planning
