// TrajectoryTiming: limits are never exceeded, the trajectory rests at both ends, stop-at-corner
// timing passes through every waypoint, and a one-joint move takes the trapezoid's time.
#include <gtest/gtest.h>

#include <random>

#include "planning/trajectory_timing.h"
#include "sim/world.h"
#include "tests/planning/arm_fixture.h"

namespace evb::planning {
namespace {

using testing::testKinematics;

std::vector<ArmConfig> randomPath(std::mt19937& rng, int n) {
  const ArmLimits& lim = testKinematics().limits();
  std::vector<ArmConfig> path;
  for (int i = 0; i < n; ++i) {
    ArmConfig q;
    for (int j = 0; j < kArmDof; ++j)
      q[j] = std::uniform_real_distribution<double>(0.5 * lim.lower_rad[j],
                                                    0.5 * lim.upper_rad[j])(rng);
    path.push_back(q);
  }
  return path;
}

void expectWithinLimits(const JointTrajectory& t, const ArmLimits& lim) {
  ASSERT_GE(t.times_s.size(), 2u);
  EXPECT_EQ(t.positions_rad.size(), t.times_s.size());
  EXPECT_EQ(t.velocities_radps.size(), t.times_s.size());
  EXPECT_EQ(t.times_s.front(), 0.0);
  EXPECT_TRUE(t.velocities_radps.front().isZero());
  EXPECT_TRUE(t.velocities_radps.back().isZero());
  for (std::size_t k = 0; k < t.times_s.size(); ++k) {
    for (int j = 0; j < kArmDof; ++j)
      ASSERT_LE(std::abs(t.velocities_radps[k][j]), lim.max_velocity_radps[j] * (1 + 1e-9)) << k;
    ASSERT_TRUE(testKinematics().withinLimits(t.positions_rad[k], 1e-9));
    if (k == 0) continue;
    const double dt = t.times_s[k] - t.times_s[k - 1];
    ASSERT_GT(dt, 0.0);
    for (int j = 0; j < kArmDof; ++j) {
      // Sampled accelerations and position-derived speeds stay inside the limits too.
      ASSERT_LE(std::abs(t.velocities_radps[k][j] - t.velocities_radps[k - 1][j]) / dt,
                lim.max_accel_radps2[j] * 1.02)
          << "sample " << k << " joint " << j;
      ASSERT_LE(std::abs(t.positions_rad[k][j] - t.positions_rad[k - 1][j]) / dt,
                lim.max_velocity_radps[j] * 1.01);
    }
  }
}

TEST(TrajectoryTiming, RandomPathsNeverExceedVelocityOrAccelerationLimits) {
  const TrajectoryTiming timing(testKinematics().limits());
  std::mt19937 rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    const auto path = randomPath(rng, 2 + trial % 6);
    for (double blend : {0.0, 0.05, 0.2}) {
      TimingOptions options;
      options.max_blend_rad = blend;
      const JointTrajectory t = timing.time(path, options);
      expectWithinLimits(t, timing.limits());
      EXPECT_LT((t.positions_rad.front() - path.front()).norm(), 1e-12);
      EXPECT_LT((t.positions_rad.back() - path.back()).norm(), 1e-12);
    }
  }
}

TEST(TrajectoryTiming, StoppingAtCornersPassesThroughEveryWaypoint) {
  const TrajectoryTiming timing(testKinematics().limits());
  std::mt19937 rng(2);
  const auto path = randomPath(rng, 5);
  TimingOptions options;
  options.max_blend_rad = 0.0;
  options.sample_dt_s = 0.002;
  const JointTrajectory t = timing.time(path, options);
  for (const auto& w : path) {
    double nearest = 1e9;
    for (const auto& q : t.positions_rad) nearest = std::min(nearest, (q - w).norm());
    EXPECT_LT(nearest, 1e-3);
  }
  // With blends the trajectory cuts the corners by at most the blend reach.
  options.max_blend_rad = 0.1;
  const JointTrajectory blended = timing.time(path, options);
  expectWithinLimits(blended, timing.limits());
  for (std::size_t k = 1; k + 1 < path.size(); ++k) {
    double nearest = 1e9;
    for (const auto& q : blended.positions_rad) nearest = std::min(nearest, (q - path[k]).norm());
    EXPECT_LE(nearest, 0.1);
  }
}

TEST(TrajectoryTiming, BlendingAGentleCornerIsFasterThanStopping) {
  const TrajectoryTiming timing(testKinematics().limits());
  ArmConfig a = ArmConfig::Zero(), b = ArmConfig::Zero(), c = ArmConfig::Zero();
  b[0] = 1.0;
  c[0] = 1.0 + std::cos(0.5);
  c[1] = std::sin(0.5);  // a 29 deg turn in joints 1 and 2
  TimingOptions stop, blend;
  stop.max_blend_rad = 0.0;
  blend.max_blend_rad = 0.2;
  const JointTrajectory t_stop = timing.time({a, b, c}, stop);
  const JointTrajectory t_blend = timing.time({a, b, c}, blend);
  expectWithinLimits(t_blend, timing.limits());
  EXPECT_LT(t_blend.duration_s(), 0.9 * t_stop.duration_s());
}

TEST(TrajectoryTiming, OneJointMoveTakesTheTrapezoidTime) {
  const ArmLimits& lim = testKinematics().limits();
  const TrajectoryTiming timing(lim);
  ArmConfig a = ArmConfig::Zero(), b = ArmConfig::Zero();
  b[3] = 2.0;  // joint 4: 75 deg/s, 11.36 rad/s^2
  TimingOptions options;
  options.sample_dt_s = 0.001;
  const JointTrajectory t = timing.time({a, b}, options);
  // Half of the acceleration limit goes to the tangential profile (the rest covers curvature).
  const double v = lim.max_velocity_radps[3], acc = 0.5 * lim.max_accel_radps2[3];
  const double expected = 2.0 / v + v / acc;
  EXPECT_NEAR(t.duration_s(), expected, 0.01 * expected);
  double peak = 0.0;
  for (const auto& qd : t.velocities_radps) peak = std::max(peak, qd[3]);
  EXPECT_NEAR(peak, v, 0.01 * v);
  // positionAt interpolates between samples and holds the ends.
  EXPECT_LT((t.positionAt(-1.0) - a).norm(), 1e-12);
  EXPECT_LT((t.positionAt(t.duration_s() + 1.0) - b).norm(), 1e-12);
  EXPECT_NEAR(t.positionAt(0.5 * t.duration_s())[3], 1.0, 1e-3);
}

TEST(TrajectoryTiming, DegenerateTrajectoriesAndTheEndsOfOne) {
  const TrajectoryTiming timing(testKinematics().limits());
  EXPECT_TRUE(timing.time({}).empty());
  const JointTrajectory one = timing.time({ArmConfig::Constant(0.1), ArmConfig::Constant(0.1)});
  ASSERT_EQ(one.times_s.size(), 1u);
  EXPECT_EQ(one.duration_s(), 0.0);
  ArmConfig b = ArmConfig::Zero();
  b[0] = 0.5;
  const JointTrajectory t = timing.time({ArmConfig::Zero(), b});
  ASSERT_EQ(t.positions_rad.size(), t.times_s.size());
  ASSERT_EQ(t.velocities_radps.size(), t.times_s.size());
  EXPECT_EQ(t.positions_rad.back()[0], 0.5);
  EXPECT_EQ(t.positionAt(t.duration_s() + 1.0)[0], 0.5);
  EXPECT_EQ(t.positionAt(-1.0)[0], 0.0);
}

}  // namespace
}  // namespace evb::planning
