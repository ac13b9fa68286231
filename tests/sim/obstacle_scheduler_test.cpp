// Case B's obstacle policy: where and when obstacles appear, deterministically per seed.
#include "sim/obstacle_scheduler.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "tests/sim/world_test_util.h"

namespace evb::sim {
namespace {

std::vector<Eigen::Vector2d> lPath() {  // 4 m along x, then 3 m along y
  std::vector<Eigen::Vector2d> path;
  for (int i = 0; i <= 40; ++i) path.emplace_back(-2.0 + 0.1 * i, -1.2);
  for (int i = 1; i <= 30; ++i) path.emplace_back(2.0, -1.2 + 0.1 * i);
  return path;
}

double distanceToPath(const std::vector<Eigen::Vector2d>& path, const Eigen::Vector2d& p,
                      double* arc) {
  double best = 1e9, s = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    Eigen::Vector2d a = path[i - 1], b = path[i];
    double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    double d = (a + t * (b - a) - p).norm();
    if (d < best) {
      best = d;
      *arc = s + t * (b - a).norm();
    }
    s += (b - a).norm();
  }
  return best;
}

TEST(ObstacleScheduler, CaseBPutsAnObstacleOnThePathOneAndAHalfToThreeMetresAhead) {
  const Scenario& s = testing::assets("case_b").scenario;
  ObstacleScheduler a(s.obstacle_policy, 9), b(s.obstacle_policy, 9);
  auto path = lPath();
  for (int k = 0; k < 50; ++k) {
    auto o = a.onDriveStart(k % 2 ? DriveKind::kToBin : DriveKind::kToOtherSide, path);
    auto o2 = b.onDriveStart(k % 2 ? DriveKind::kToBin : DriveKind::kToOtherSide, path);
    ASSERT_TRUE(o.has_value());
    ASSERT_TRUE(o2.has_value());
    EXPECT_EQ(o->pose.x, o2->pose.x);  // same seed, same obstacles
    double arc = 0.0;
    double d = distanceToPath(path, {o->pose.x, o->pose.y}, &arc);
    EXPECT_LE(d, s.obstacle_policy.lateral_max_m + 1e-9);
    EXPECT_GE(arc, 1.5 - 0.11);
    EXPECT_LE(arc, 3.0 + 0.11);
    EXPECT_DOUBLE_EQ(o->lifetime_s, s.obstacle_policy.lifetime_s);
  }
  EXPECT_FALSE(a.onDriveStart(DriveKind::kOther, path).has_value());
  std::vector<Eigen::Vector2d> short_path = {{0, 0}, {1.5, 0}};
  EXPECT_FALSE(a.onDriveStart(DriveKind::kToBin, short_path).has_value());
}

TEST(ObstacleScheduler, CaseAHasNoObstacles) {
  const Scenario& s = testing::assets("case_a").scenario;
  ObstacleScheduler a(s.obstacle_policy, 1);
  EXPECT_FALSE(a.onDriveStart(DriveKind::kToBin, lPath()).has_value());
}

}  // namespace
}  // namespace evb::sim
