// AMCL: convergence from a wrong initial pose, tracking accuracy, determinism by seed, speed.
#include "planning/amcl.h"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>
#include <string>

#include "tests/planning/nav_sim.h"

namespace evb::planning {
namespace {

struct AmclRun {
  sim::Pose2 estimate, truth;
  double error_after_3s_m = 0.0;
  double max_error_after_5s_m = 0.0;
  double max_yaw_error_after_5s_rad = 0.0;
  double mean_update_ms = 0.0;
  int updates = 0;
  std::size_t particles_after_first_resample = 0;
  std::size_t particles_at_end = 0;
};

// Drives the kinematic base on a fixed arc near the workstation, feeding odometry and scans.
AmclRun runAmcl(std::uint64_t seed, const sim::Pose2& init_error, double sigma_xy, double sigma_yaw,
                double beam_weight = AmclConfig{}.beam_weight) {
  static const auto map = std::make_shared<const OccupancyMap>(testing::workstationGrid());
  static const testing::Scene2 scene = testing::workstationScene();
  AmclConfig cfg;
  cfg.seed = seed;
  cfg.beam_weight = beam_weight;
  Amcl amcl(map, cfg);
  const sim::Pose2 start{-3.6, -2.9, 0.0};
  testing::KinematicBase base(start, BaseLimits{}, seed + 100);
  testing::LaserSim lasers;
  std::mt19937_64 rng(seed + 200);
  amcl.initialize({start.x + init_error.x, start.y + init_error.y, start.yaw + init_error.yaw},
                  sigma_xy, sigma_yaw);
  AmclRun r;
  double ms = 0.0;
  const double dt = 0.08;  // one scan pair per step (12.5 Hz)
  for (int k = 0; k * dt < 12.0; ++k) {
    const double t = k * dt;
    const auto scans = lasers.scan(scene, base.truePose(), t, rng);
    if (amcl.update(base.odometry(), scans)) {
      ms += amcl.lastUpdateMs();
      ++r.updates;
      if (amcl.resamples() == 1 && r.particles_after_first_resample == 0)
        r.particles_after_first_resample = amcl.particles().size();
    }
    const sim::Pose2 e = amcl.estimate(), g = base.truePose();
    const double err = std::hypot(e.x - g.x, e.y - g.y);
    if (std::abs(t - 3.0) < 1e-9) r.error_after_3s_m = err;
    if (t >= 5.0) {
      r.max_error_after_5s_m = std::max(r.max_error_after_5s_m, err);
      r.max_yaw_error_after_5s_rad =
          std::max(r.max_yaw_error_after_5s_rad, std::abs(wrapAngle(e.yaw - g.yaw)));
    }
    // A gentle S-curve: forward, sideways and turning, always at least 0.8 m from obstacles.
    base.step({0.35, 0.1 * std::sin(0.5 * t), 0.12 * std::cos(0.3 * t)}, dt);
  }
  r.particles_at_end = amcl.particles().size();
  r.estimate = amcl.estimate();
  r.truth = base.truePose();
  r.mean_update_ms = r.updates ? ms / r.updates : 0.0;
  return r;
}

TEST(AmclTest, ConvergesFromA30cmAnd10DegreeInitialError) {
  const double a = 0.7;  // direction of the position error
  const sim::Pose2 err{0.3 * std::cos(a), 0.3 * std::sin(a), 10.0 * M_PI / 180.0};
  AmclRun r = runAmcl(3, err, 0.3, 0.2);
  EXPECT_LT(r.error_after_3s_m, 0.10);
  EXPECT_LT(r.max_error_after_5s_m, 0.05);
  EXPECT_LT(r.max_yaw_error_after_5s_rad, 2.0 * M_PI / 180.0);
  EXPECT_GT(r.updates, 50);
}

TEST(AmclTest, TracksWithCentimetreErrorFromAKnownStartAndIsFast) {
  AmclRun r = runAmcl(5, {}, 0.05, 0.03);
  EXPECT_LT(r.max_error_after_5s_m, 0.03);
  // The budget is 5 ms per update with 1,000 particles; leave room for sanitizer builds.
  EXPECT_LT(r.mean_update_ms, 15.0);
}

TEST(AmclTest, KeepsAsManyParticlesAsTheSpreadNeeds) {
  // Started 30 cm and 10 degrees off with a wide cloud, and with beams weighted so little that
  // one scan cannot settle it, the first resampling spans many histogram bins and keeps far more
  // than the minimum. A converged cloud (a few cm) fills one bin, or two where it straddles a bin
  // edge: 200 or 330 particles with the defaults.
  const AmclConfig defaults;
  const AmclRun r = runAmcl(3, {0.2, 0.2, 0.17}, 0.3, 0.2, 0.02);
  EXPECT_GT(r.particles_after_first_resample, 2u * defaults.min_particles);
  EXPECT_LE(r.particles_after_first_resample, static_cast<std::size_t>(defaults.num_particles));
  EXPECT_GE(r.particles_at_end, static_cast<std::size_t>(defaults.min_particles));
  EXPECT_LE(r.particles_at_end, 330u);
  EXPECT_LT(r.max_error_after_5s_m, 0.05);
}

TEST(AmclTest, AKldBinOrErrorThatIsNotPositiveIsRefusedByName) {
  const auto map = std::make_shared<const OccupancyMap>(testing::workstationGrid());
  AmclConfig cfg;
  cfg.kld_bin_xy_m = 0.0;
  try {
    Amcl amcl(map, cfg);
    FAIL() << "a zero bin size was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("kld_bin_xy_m"), std::string::npos) << e.what();
  }
  cfg = AmclConfig{};
  cfg.kld_err = -0.01;
  EXPECT_THROW(Amcl(map, cfg), std::invalid_argument);
  cfg = AmclConfig{};
  cfg.kld_bin_yaw_rad = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(Amcl(map, cfg), std::invalid_argument);
}

TEST(AmclTest, DeterministicForASeed) {
  const sim::Pose2 err{0.2, -0.1, 0.1};
  AmclRun a = runAmcl(11, err, 0.3, 0.2), b = runAmcl(11, err, 0.3, 0.2),
          c = runAmcl(12, err, 0.3, 0.2);
  EXPECT_EQ(a.estimate.x, b.estimate.x);
  EXPECT_EQ(a.estimate.y, b.estimate.y);
  EXPECT_EQ(a.estimate.yaw, b.estimate.yaw);
  EXPECT_NE(a.estimate.x, c.estimate.x);
}

}  // namespace
}  // namespace evb::planning
