// Adaptive Monte Carlo localisation: a particle filter over (x, y, yaw) in the map frame with the
// omnidirectional odometry motion model and a likelihood-field model over both laser scans, its
// sample size adapted at each resampling by KLD-sampling.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <random>
#include <span>
#include <vector>

#include "planning/nav_types.h"
#include "planning/occupancy_map.h"
#include "sim/types.h"

namespace evb::planning {

struct AmclConfig {
  int num_particles = 1000;  // drawn at initialisation; the most the filter ever keeps
  // KLD-sampling (Fox, 2003): each resampling keeps as many particles as the spread of the
  // posterior needs, so that the sample's KL divergence from it stays below kld_err with
  // probability 1 - delta (kld_z is that upper standard normal quantile), counted over histogram
  // bins of kld_bin_xy_m x kld_bin_xy_m x kld_bin_yaw_rad, and never fewer than min_particles.
  // A converged filter runs on the minimum; a spread one grows back towards num_particles.
  int min_particles = 200;
  double kld_err = 0.01;
  double kld_z = 2.326;  // delta = 0.01
  double kld_bin_xy_m = 0.5;
  double kld_bin_yaw_rad = 0.1745;  // 10 degrees
  // Motion noise (standard deviations per unit of motion since the last filter update).
  double trans_per_m = 0.05;    // along-track and cross-track, per metre driven
  double trans_per_rad = 0.01;  // per radian turned
  double rot_per_rad = 0.05;    // yaw, per radian turned
  double rot_per_m = 0.02;      // yaw, per metre driven
  double jitter_m = 0.002;      // floor on the per-update noise, so particles never collapse
  double jitter_rad = 0.002;
  // Likelihood field.
  double sigma_hit_m = 0.05;
  double z_hit = 0.9;
  double z_rand = 0.1;
  double max_range_m = 12.0;           // farther returns are not used
  double likelihood_max_dist_m = 0.5;  // distances are clamped here
  int likelihood_upsample = 2;         // field cells per map cell along each axis
  double beam_weight = 1.0;            // exponent on each beam's likelihood (beams correlate)
  int beams_per_scan = 60;
  // Filter updates only after this much motion (or when forced).
  double update_min_d_m = 0.02;
  double update_min_a_rad = 0.02;
  double resample_ess_fraction = 0.5;  // resample when N_eff < fraction * N (low variance)
  std::uint64_t seed = 1;
};

/// One hypothesis of the base pose with its normalised weight.
struct Particle {
  sim::Pose2 pose;
  double weight = 0.0;
};

/// AMCL. Guarantees: deterministic for a given seed and input sequence; estimate() is always the
/// filter's weighted mean composed with the odometry motion since the last filter update, so it
/// moves smoothly between scans. Not thread-safe.
class Amcl {
 public:
  /// Throws std::invalid_argument, naming the field, for a KLD error or bin size that is not a
  /// positive number.
  Amcl(std::shared_ptr<const OccupancyMap> map, AmclConfig config = {});

  /// Draws the particles around `mean` (Gaussian in x, y, yaw). The next odometry pose becomes the
  /// motion reference.
  void initialize(const sim::Pose2& mean, double sigma_xy_m, double sigma_yaw_rad);
  bool initialized() const { return initialized_; }
  /// Feeds the odometry pose (odom frame) and, when present, new scans. Runs a filter update
  /// (motion
  /// + sensor + adaptive resampling) if the base moved enough since the last one, or if forced and
  /// scans are given. Returns true if it updated.
  bool update(const sim::Pose2& odometry, std::span<const sim::LaserScan> scans,
              bool force = false);

  sim::Pose2 estimate() const;
  /// Covariance of (x, y, yaw) over the particles at the last filter update.
  Eigen::Matrix3d covariance() const { return covariance_; }
  /// Mean beam likelihood ratio of the estimate at the last update: ~1 when the scans fit the map,
  /// ~z_rand-level when they do not (localisation lost or heavy occlusion).
  double fitQuality() const { return fit_quality_; }
  const std::vector<Particle>& particles() const { return particles_; }
  double lastUpdateMs() const { return last_update_ms_; }
  int updates() const { return updates_; }
  int resamples() const { return resamples_; }
  const AmclConfig& config() const { return config_; }

 private:
  void motionUpdate(const sim::Pose2& delta_B);
  void sensorUpdate(std::span<const sim::LaserScan> scans);
  void resampleLowVariance();
  int kldSampleSize() const;
  void computeEstimate();
  double logLikelihoodAt(double x, double y) const;

  std::shared_ptr<const OccupancyMap> map_;
  AmclConfig config_;
  std::vector<float> log_likelihood_;  // per field cell (map cells / likelihood_upsample)
  int field_width_ = 0, field_height_ = 0;
  double field_resolution_ = 0.05;
  double inv_field_resolution_ = 20.0;
  double field_origin_x_ = 0.0, field_origin_y_ = 0.0;  // the map's origin, read once
  float log_out_of_map_ = 0.0f;
  float log_best_ = 0.0f;
  std::vector<Particle> particles_;
  std::mt19937_64 rng_;
  bool initialized_ = false;
  bool have_odom_ref_ = false;
  sim::Pose2 odom_ref_;  // odometry at the last filter update
  sim::Pose2 odom_latest_;
  sim::Pose2 mean_;  // filter estimate at the last update
  Eigen::Matrix3d covariance_ = Eigen::Matrix3d::Zero();
  double fit_quality_ = 1.0;
  double last_update_ms_ = 0.0;
  int updates_ = 0;
  int resamples_ = 0;
  std::vector<Eigen::Vector2d> beam_points_B_;  // scratch: subsampled endpoints in the base frame
};

}  // namespace evb::planning
