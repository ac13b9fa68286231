// Elastic band: bubbles over the costmap, deformation around new obstacles, breaking when blocked.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>

#include "planning/astar.h"
#include "planning/elastic_band.h"
#include "tests/planning/nav_sim.h"

namespace evb::planning {
namespace {

double minDistanceTo(const std::vector<Bubble>& bubbles, const Eigen::Vector2d& p) {
  double d = 1e9;
  for (const auto& b : bubbles) d = std::min(d, (b.b - p).norm());
  return d;
}

// Within the band's 4 m horizon (what update() guarantees).
void expectConnectedAndFree(const ElasticBand& band, const Costmap& cm) {
  const auto& b = band.bubbles();
  ASSERT_GE(b.size(), 2u);
  double s = 0.0;
  for (std::size_t i = 0; i + 1 < b.size() && s <= 4.0; ++i) {
    s += (b[i + 1].b - b[i].b).norm();
    const double d = (b[i + 1].b - b[i].b).norm();
    EXPECT_LE(d, 0.30 + 1e-9) << i;
    if (d > 0.05) {
      EXPECT_LT(d, 0.9 * (b[i].radius_m + b[i + 1].radius_m) + 1e-9) << i;
    }
    EXPECT_FALSE(cm.footprintCollides({b[i].b.x(), b[i].b.y(), b[i].yaw})) << i;
  }
}

TEST(EbandTest, BandFollowsTheGlobalPathAndStaysConnected) {
  auto map = std::make_shared<OccupancyMap>(testing::workstationGrid());
  Costmap cm(map);
  AStar astar;
  testing::WorkstationPoses poses;
  PlanResult plan = astar.plan(cm, poses.start, poses.view_bottom);
  ASSERT_TRUE(plan.ok);
  ElasticBand band;
  band.setPath(plan.path, cm);
  ASSERT_TRUE(band.update(cm, poses.start)) << band.brokenReason();
  expectConnectedAndFree(band, cm);
  // Contraction never makes the band longer than the global path.
  EXPECT_LE(band.length(), plan.length_m + 0.05);
  EXPECT_NEAR(band.bubbles().back().b.x(), poses.view_bottom.x, 1e-9);
  // p(b) is the free radius: distance to the nearest lethal cell minus the inscribed radius.
  for (const auto& b : band.bubbles()) {
    EXPECT_NEAR(b.radius_m, std::min(cm.distanceAt(b.b.x(), b.b.y()) - 0.315, 1.0), 1e-9);
  }
}

TEST(EbandTest, NewObstacleNearTheBandDeformsItAwayWithoutBreaking) {
  auto map = std::make_shared<OccupancyMap>(testing::workstationGrid());
  Costmap cm(map);
  AStar astar;
  const sim::Pose2 start{-3.3, 2.6, 0.0}, goal{3.3, 2.6, 0.0};
  PlanResult plan = astar.plan(cm, start, goal);
  ASSERT_TRUE(plan.ok);
  ElasticBand band;
  band.setPath(plan.path, cm);
  ASSERT_TRUE(band.update(cm, start));

  // A 0.3 m obstacle 0.45 m beside the band (which keeps to the middle of the free space).
  double band_y = 0.0;
  for (const auto& b : band.bubbles()) {
    if (std::abs(b.b.x()) < std::abs(band_y - 1e9) && std::abs(b.b.x()) < 0.2) band_y = b.b.y();
  }
  const Eigen::Vector2d obstacle(0.0, band_y - 0.45);
  for (double a = 0; a < 2 * M_PI; a += 0.05) {
    cm.markObstacle(obstacle.x() + 0.15 * std::cos(a), obstacle.y() + 0.15 * std::sin(a));
  }
  cm.refresh();
  const double before = minDistanceTo(band.bubbles(), obstacle);
  std::vector<double> times;
  for (int i = 0; i < 30; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(band.update(cm, start)) << band.brokenReason();
    times.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::nth_element(times.begin(), times.begin() + 15, times.end());
  const double ms = times[15];
  const double after = minDistanceTo(band.bubbles(), obstacle);
  EXPECT_GT(after, before + 0.1);         // pushed away
  EXPECT_GT(after, 0.15 + 0.315 + 0.05);  // the base's centre disc clears it
  expectConnectedAndFree(band, cm);
  EXPECT_LT(ms, 5.0);  // median update, generous for loaded CI machines (the benchmark: <= 2 ms)
}

TEST(EbandTest, ObstacleAcrossTheCorridorBreaksTheBand) {
  auto map = std::make_shared<OccupancyMap>(testing::corridorGrid());
  Costmap cm(map);
  AStar astar;
  const sim::Pose2 start{-4.0, 0.0, 0.0}, goal{4.0, 0.0, 0.0};
  PlanResult plan = astar.plan(cm, start, goal);
  ASSERT_TRUE(plan.ok) << plan.reason;
  ElasticBand band;
  band.setPath(plan.path, cm);
  ASSERT_TRUE(band.update(cm, start));
  for (double y = -0.5; y <= 0.5; y += 0.02) cm.markObstacle(-1.0, y);
  cm.refresh();
  EXPECT_FALSE(band.update(cm, start));
  EXPECT_TRUE(band.broken());
  EXPECT_FALSE(band.brokenReason().empty());
}

}  // namespace
}  // namespace evb::planning
