// Costmap: static layer, laser marking/clearing, inflation and the exact rectangle footprint test.
#include "planning/costmap.h"

#include <gtest/gtest.h>

#include <random>

#include "tests/planning/nav_sim.h"

namespace evb::planning {
namespace {

using testing::Circle2;

// Brute force: is any lethal cell centre strictly inside the rectangle?
bool bruteCollides(const Costmap& cm, const sim::Pose2& p) {
  const Footprint f = cm.config().footprint;
  const double c = std::cos(p.yaw), s = std::sin(p.yaw);
  for (int iy = 0; iy < cm.height(); ++iy) {
    for (int ix = 0; ix < cm.width(); ++ix) {
      if (!cm.lethal(ix, iy)) continue;
      const Eigen::Vector2d q = cm.cellCenter(ix, iy);
      const double bx = c * (q.x() - p.x) + s * (q.y() - p.y),
                   by = -s * (q.x() - p.x) + c * (q.y() - p.y);
      const double pad = cm.config().footprint_padding_m;
      if (std::abs(bx) <= 0.5 * f.length_m + pad && std::abs(by) <= 0.5 * f.width_m + pad)
        return true;
    }
  }
  return false;
}

TEST(CostmapTest, StaticLayerIsLethalAndInflationDecaysWithDistance) {
  auto map = std::make_shared<OccupancyMap>(testing::workstationGrid());
  Costmap cm(map);
  // Table centre lethal; inscribed band next to it; cost falls off with distance; far away free.
  const Cell table = cm.worldToCell(0.0, 0.0);
  EXPECT_EQ(cm.cost(table.ix, table.iy), Costmap::kLethal);
  EXPECT_EQ(cm.costAt(0.0, 0.6 + 0.2), Costmap::kInscribed);
  const int c1 = cm.costAt(0.0, 0.6 + 0.4), c2 = cm.costAt(0.0, 0.6 + 0.7);
  EXPECT_GT(c1, c2);
  EXPECT_GT(c2, 0);
  EXPECT_EQ(cm.costAt(-3.3, 2.4), Costmap::kFree);
  // Distances are to cell centres: the table's top row of cells is centred at y = 0.575.
  EXPECT_NEAR(cm.distanceAt(0.0, 1.6), 1.025, 1e-3);
}

TEST(CostmapTest, FootprintTestMatchesBruteForceOnRandomPoses) {
  auto map = std::make_shared<OccupancyMap>(testing::workstationGrid());
  Costmap cm(map);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ux(-4.3, 4.3), uy(-3.3, 3.3), ua(-M_PI, M_PI);
  int collisions = 0;
  for (int i = 0; i < 400; ++i) {
    const sim::Pose2 p{ux(rng), uy(rng), ua(rng)};
    const bool expect = bruteCollides(cm, p);
    ASSERT_EQ(cm.footprintCollides(p), expect) << p.x << " " << p.y << " " << p.yaw;
    collisions += expect;
  }
  EXPECT_GT(collisions, 40);
  EXPECT_LT(collisions, 360);
  // The view point fits (0.10 m from the table), turned across the aisle it would not.
  testing::WorkstationPoses poses;
  EXPECT_FALSE(cm.footprintCollides(poses.view_top));
  EXPECT_FALSE(cm.footprintCollides(poses.place_cover_plate_a));
  EXPECT_TRUE(cm.footprintCollides({poses.view_top.x, poses.view_top.y, M_PI / 2}));
}

// The workstation with a round obstacle 1.6 m ahead of the robot (its near face at x = -2.25),
// and the lasers that scan it.
struct RoomWithAnObstacle {
  std::shared_ptr<OccupancyMap> map = std::make_shared<OccupancyMap>(testing::workstationGrid());
  testing::Scene2 scene = withObstacle(testing::workstationScene());
  testing::LaserSim lasers;
  std::mt19937_64 rng{1};
  sim::Pose2 robot{-3.6, -2.9, 0.0};

  static testing::Scene2 withObstacle(testing::Scene2 scene) {
    scene.circles.push_back({-2.0, -2.9, 0.25});
    return scene;
  }
  std::vector<sim::LaserScan> scan(double t_s) { return lasers.scan(scene, robot, t_s, rng); }
};

TEST(CostmapTest, LaserScansMarkNewObstaclesAndClearThemWhenGone) {
  RoomWithAnObstacle room;
  Costmap cm(room.map);
  const sim::Pose2 robot = room.robot;
  auto scans = room.scan(0.0);
  cm.updateFromScans(robot, scans);
  // The obstacle's near face is marked, the static walls are not duplicated, free space stays free.
  const Cell face = cm.worldToCell(-2.25 + 0.01, -2.9);
  EXPECT_TRUE(cm.obstacleMarked(face.ix, face.iy));
  EXPECT_EQ(cm.costAt(-2.24, -2.9), Costmap::kLethal);
  EXPECT_EQ(cm.costAt(-2.45, -2.9), Costmap::kInscribed);
  EXPECT_LT(cm.costAt(-2.7, -2.9), Costmap::kInscribed);
  int marked = 0;
  for (auto v : cm.obstacleLayer()) marked += v;
  EXPECT_GT(marked, 5);
  EXPECT_LT(marked, 60);
  // Remove it: the beams now pass through and clear the cells.
  room.scene.circles.clear();
  scans = room.scan(0.1);
  cm.updateFromScans(robot, scans);
  EXPECT_FALSE(cm.obstacleMarked(face.ix, face.iy));
  EXPECT_LT(cm.costAt(-2.24, -2.9), Costmap::kInscribed);
}

TEST(CostmapTest, AScanThatChangesNoMarkLeavesTheCostsAsTheyWere) {
  // Scans of an unchanged room mark and clear what the last ones did: the costs stand, with no
  // new version; a mark set by hand since the last refresh is still taken in by the next scan.
  RoomWithAnObstacle room;
  Costmap cm(room.map);
  const sim::Pose2 robot = room.robot;
  const auto scans = room.scan(0.0);
  cm.updateFromScans(robot, scans);
  const std::uint64_t version = cm.version();
  const std::vector<std::uint8_t> costs = cm.costs();
  cm.updateFromScans(robot, scans);
  EXPECT_EQ(cm.version(), version);
  EXPECT_EQ(cm.costs(), costs);

  cm.markObstacle(-1.6, -2.9);  // in the obstacle's shadow, where no beam clears it
  cm.updateFromScans(robot, scans);
  EXPECT_GT(cm.version(), version);
  EXPECT_EQ(cm.costAt(-1.6, -2.9), Costmap::kLethal);
  Costmap rebuilt(room.map);  // the same layers, refreshed from scratch
  rebuilt.markObstacle(-1.6, -2.9);
  rebuilt.updateFromScans(robot, scans);
  EXPECT_EQ(cm.costs(), rebuilt.costs());
}

TEST(CostmapTest, AMarkUnderTheBaseIsClearedByItsNextScans) {
  // An obstacle that stood where the base now stands (it went while the base drove in) left
  // marks the lasers at the base's corners cannot see past the body to clear; kept, they put
  // every plan from here in collision.
  auto map = std::make_shared<OccupancyMap>(testing::workstationGrid());
  Costmap cm(map);
  const sim::Pose2 robot{-3.0, -2.6, 0.4};
  const double c = std::cos(robot.yaw), s = std::sin(robot.yaw);
  const auto at = [&](double bx, double by) {
    return Eigen::Vector2d(robot.x + c * bx - s * by, robot.y + s * bx + c * by);
  };
  const Eigen::Vector2d under = at(0.3, 0.1), beside = at(0.0, 0.6);
  cm.markObstacle(under.x(), under.y());
  cm.markObstacle(beside.x(), beside.y());
  cm.refresh();
  ASSERT_TRUE(cm.footprintCollides(robot));

  cm.updateFromScans(robot, {});  // no beam clears anything
  const Cell u = cm.worldToCell(under.x(), under.y());
  const Cell b = cm.worldToCell(beside.x(), beside.y());
  EXPECT_FALSE(cm.obstacleMarked(u.ix, u.iy));
  EXPECT_TRUE(cm.obstacleMarked(b.ix, b.iy)) << "only what lies under the body is cleared";
  EXPECT_FALSE(cm.footprintCollides(robot, 0.0));
}

}  // namespace
}  // namespace evb::planning
