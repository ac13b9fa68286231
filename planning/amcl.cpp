// AMCL: omni odometry motion model, likelihood-field sensor model, ESS-triggered low-variance
// resampling to the size KLD-sampling gives.
#include "planning/amcl.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace evb::planning {
namespace {

sim::Pose2 relative(const sim::Pose2& from, const sim::Pose2& to) {
  const double c = std::cos(from.yaw), s = std::sin(from.yaw);
  const double dx = to.x - from.x, dy = to.y - from.y;
  return {c * dx + s * dy, -s * dx + c * dy, wrapAngle(to.yaw - from.yaw)};
}

sim::Pose2 compose(const sim::Pose2& a, const sim::Pose2& b) {
  const double c = std::cos(a.yaw), s = std::sin(a.yaw);
  return {a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, wrapAngle(a.yaw + b.yaw)};
}

}  // namespace

Amcl::Amcl(std::shared_ptr<const OccupancyMap> map, AmclConfig config)
    : map_(std::move(map)), config_(config), rng_(config.seed) {
  // The KLD bound divides by these: a zero would make the sample size (and the bins) undefined.
  for (const auto& [name, value] :
       {std::pair{"kld_err", config.kld_err}, std::pair{"kld_bin_xy_m", config.kld_bin_xy_m},
        std::pair{"kld_bin_yaw_rad", config.kld_bin_yaw_rad}}) {
    if (!(value > 0.0) || !std::isfinite(value))
      throw std::invalid_argument(std::string("AmclConfig::") + name + " must be positive, got " +
                                  std::to_string(value));
  }
  // Likelihood field, precomputed once. The distance to the obstacle surface is taken from a
  // signed distance (positive in free space, negative inside obstacles, zero on the boundary
  // between cells), interpolated onto a finer grid: an unsigned field measured to cell centres
  // would reward endpoints that fall inside obstacles and bias the estimate toward walls.
  const int w = map_->width(), h = map_->height();
  const double res = map_->resolution();
  std::vector<std::uint8_t> occ(static_cast<std::size_t>(w) * h), freec(occ.size());
  for (int iy = 0; iy < h; ++iy) {
    for (int ix = 0; ix < w; ++ix) {
      const bool o = map_->occupied(ix, iy);
      occ[static_cast<std::size_t>(iy) * w + ix] = o;
      freec[static_cast<std::size_t>(iy) * w + ix] = !o;
    }
  }
  const std::vector<float> to_occ = distanceTransformCells(occ, w, h);
  const std::vector<float> to_free = distanceTransformCells(freec, w, h);
  std::vector<float> signed_m(occ.size());
  for (std::size_t i = 0; i < occ.size(); ++i) {
    signed_m[i] = static_cast<float>(occ[i] ? -(to_free[i] - 0.5) * res : (to_occ[i] - 0.5) * res);
  }
  const int up = std::max(1, config_.likelihood_upsample);
  field_width_ = w * up;
  field_height_ = h * up;
  field_resolution_ = res / up;
  inv_field_resolution_ = 1.0 / field_resolution_;
  field_origin_x_ = map_->originX();
  field_origin_y_ = map_->originY();
  const double s2 = 2.0 * config_.sigma_hit_m * config_.sigma_hit_m;
  log_likelihood_.resize(static_cast<std::size_t>(field_width_) * field_height_);
  for (int fy = 0; fy < field_height_; ++fy) {
    for (int fx = 0; fx < field_width_; ++fx) {
      // Fine cell centre in coarse-cell coordinates (measured from coarse cell (0, 0)'s centre).
      const double cx = (fx + 0.5) / up - 0.5, cy = (fy + 0.5) / up - 0.5;
      const double sd = bilinear(signed_m, w, h, cx, cy);
      const double d = std::min(std::abs(sd), config_.likelihood_max_dist_m);
      log_likelihood_[static_cast<std::size_t>(fy) * field_width_ + fx] =
          static_cast<float>(std::log(config_.z_hit * std::exp(-d * d / s2) + config_.z_rand));
    }
  }
  log_out_of_map_ = static_cast<float>(std::log(config_.z_rand));
  log_best_ = static_cast<float>(std::log(config_.z_hit + config_.z_rand));
}

void Amcl::initialize(const sim::Pose2& mean, double sigma_xy_m, double sigma_yaw_rad) {
  const int n = std::max(1, config_.num_particles);
  particles_.assign(n, {});
  std::normal_distribution<double> nxy(0.0, sigma_xy_m), nyaw(0.0, sigma_yaw_rad);
  for (auto& p : particles_) {
    p.pose = {mean.x + nxy(rng_), mean.y + nxy(rng_), wrapAngle(mean.yaw + nyaw(rng_))};
    p.weight = 1.0 / n;
  }
  initialized_ = true;
  have_odom_ref_ = false;
  computeEstimate();
}

// Called for every beam of every particle (most of AMCL's time): truncation stands in for floor,
// which it equals for the non-negative coordinates inside the field; a negative one (or NaN) is
// outside the field either way.
inline double Amcl::logLikelihoodAt(double x, double y) const {
  const double fx = (x - field_origin_x_) * inv_field_resolution_;
  const double fy = (y - field_origin_y_) * inv_field_resolution_;
  if (!(fx >= 0.0 && fy >= 0.0 && fx < field_width_ && fy < field_height_)) return log_out_of_map_;
  return log_likelihood_[static_cast<std::size_t>(static_cast<int>(fy)) * field_width_ +
                         static_cast<int>(fx)];
}

void Amcl::motionUpdate(const sim::Pose2& d) {
  const double trans = std::hypot(d.x, d.y), rot = std::abs(d.yaw);
  const double sigma_t =
      std::max(config_.jitter_m, config_.trans_per_m * trans + config_.trans_per_rad * rot);
  const double sigma_r =
      std::max(config_.jitter_rad, config_.rot_per_rad * rot + config_.rot_per_m * trans);
  std::normal_distribution<double> nt(0.0, sigma_t), nr(0.0, sigma_r);
  for (auto& p : particles_) {
    // Omni model: the odometry displacement in the body frame, each axis perturbed independently.
    const sim::Pose2 noisy{d.x + nt(rng_), d.y + nt(rng_), d.yaw + nr(rng_)};
    p.pose = compose(p.pose, noisy);
  }
}

void Amcl::sensorUpdate(std::span<const sim::LaserScan> scans) {
  // Subsample each scan's valid beams into base-frame endpoints.
  beam_points_B_.clear();
  for (const auto& scan : scans) {
    const Eigen::Vector3d t = scan.X_BL.translation();
    const double yaw_BL = std::atan2(scan.X_BL.linear()(1, 0), scan.X_BL.linear()(0, 0));
    const int n = static_cast<int>(scan.ranges_m.size());
    if (n == 0) continue;
    const int step = std::max(1, n / std::max(1, config_.beams_per_scan));
    for (int i = (n % step) / 2; i < n; i += step) {
      const double r = scan.ranges_m[i];
      if (!std::isfinite(r) || r < scan.range_min_m || r > scan.range_max_m ||
          r > config_.max_range_m) {
        continue;
      }
      const double a = yaw_BL + scan.angle_min_rad + i * scan.angle_increment_rad;
      beam_points_B_.emplace_back(t.x() + r * std::cos(a), t.y() + r * std::sin(a));
    }
  }
  if (beam_points_B_.empty()) return;
  std::vector<double> logw(particles_.size());
  double max_logw = -1e300;
  for (std::size_t k = 0; k < particles_.size(); ++k) {
    const sim::Pose2& q = particles_[k].pose;
    const double c = std::cos(q.yaw), s = std::sin(q.yaw);
    double sum = 0.0;
    for (const auto& b : beam_points_B_) {
      sum += logLikelihoodAt(q.x + c * b.x() - s * b.y(), q.y + s * b.x() + c * b.y());
    }
    logw[k] = config_.beam_weight * sum + std::log(std::max(particles_[k].weight, 1e-300));
    max_logw = std::max(max_logw, logw[k]);
  }
  double total = 0.0;
  for (std::size_t k = 0; k < particles_.size(); ++k) {
    particles_[k].weight = std::exp(logw[k] - max_logw);
    total += particles_[k].weight;
  }
  for (auto& p : particles_) p.weight /= total;
}

namespace {

// The particle indices a low-variance draw of n particles takes, in order (r in [0, 1/n)).
template <typename Visit>
void lowVarianceDraw(const std::vector<Particle>& particles, int n, double r, Visit&& visit) {
  const int count = static_cast<int>(particles.size());
  double c = particles[0].weight;
  int i = 0;
  for (int m = 0; m < n; ++m) {
    const double target = r + static_cast<double>(m) / n;
    while (target > c && i < count - 1) c += particles[++i].weight;
    visit(i);
  }
}

}  // namespace

// Fox's bound on the number of samples: with k occupied bins, n = (k - 1) / (2 eps) *
// (1 - 2 / (9 (k - 1)) + sqrt(2 / (9 (k - 1))) z)^3 (the Wilson-Hilferty chi-square quantile).
// The bins are those a low-variance draw of num_particles would occupy (with its points at the
// middle of each step, so that counting draws nothing from the filter's generator).
int Amcl::kldSampleSize() const {
  const int n_max = std::max(1, config_.num_particles);
  const int n_min = std::clamp(config_.min_particles, 1, n_max);
  std::vector<std::int64_t> bins;
  bins.reserve(static_cast<std::size_t>(n_max));
  const auto cell = [](double v, double size) {
    return static_cast<std::int64_t>(std::floor(v / size));
  };
  std::int64_t last_index = -1;
  lowVarianceDraw(particles_, n_max, 0.5 / n_max, [&](int i) {
    if (i == last_index) return;
    last_index = i;
    const sim::Pose2& q = particles_[i].pose;
    // 2^20 bins per axis: far more than any map holds at half a metre.
    const std::int64_t bx = cell(q.x, config_.kld_bin_xy_m) & 0xFFFFF;
    const std::int64_t by = cell(q.y, config_.kld_bin_xy_m) & 0xFFFFF;
    const std::int64_t byaw = cell(wrapAngle(q.yaw) + M_PI, config_.kld_bin_yaw_rad) & 0xFFFFF;
    bins.push_back((bx << 40) | (by << 20) | byaw);
  });
  std::sort(bins.begin(), bins.end());
  const auto k = static_cast<double>(std::unique(bins.begin(), bins.end()) - bins.begin());
  if (k <= 1.0) return n_min;
  const double a = 2.0 / (9.0 * (k - 1.0));
  const double b = 1.0 - a + std::sqrt(a) * config_.kld_z;
  const double n = (k - 1.0) / (2.0 * config_.kld_err) * b * b * b;
  return static_cast<int>(
      std::clamp(std::ceil(n), static_cast<double>(n_min), static_cast<double>(n_max)));
}

void Amcl::resampleLowVariance() {
  const int n = kldSampleSize();
  std::vector<Particle> out;
  out.reserve(static_cast<std::size_t>(n));
  std::uniform_real_distribution<double> u(0.0, 1.0 / n);
  lowVarianceDraw(particles_, n, u(rng_), [&](int i) {
    out.push_back({particles_[i].pose, 1.0 / n});
  });
  particles_ = std::move(out);
  ++resamples_;
}

void Amcl::computeEstimate() {
  double sx = 0, sy = 0, sc = 0, ss = 0, wsum = 0;
  for (const auto& p : particles_) {
    sx += p.weight * p.pose.x;
    sy += p.weight * p.pose.y;
    sc += p.weight * std::cos(p.pose.yaw);
    ss += p.weight * std::sin(p.pose.yaw);
    wsum += p.weight;
  }
  if (wsum <= 0.0) return;
  mean_ = {sx / wsum, sy / wsum, std::atan2(ss, sc)};
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : particles_) {
    const Eigen::Vector3d e(p.pose.x - mean_.x, p.pose.y - mean_.y,
                            wrapAngle(p.pose.yaw - mean_.yaw));
    cov += p.weight / wsum * e * e.transpose();
  }
  covariance_ = cov;
}

bool Amcl::update(const sim::Pose2& odometry, std::span<const sim::LaserScan> scans, bool force) {
  odom_latest_ = odometry;
  if (!initialized_) return false;
  if (!have_odom_ref_) {
    odom_ref_ = odometry;
    have_odom_ref_ = true;
    if (!force) return false;
  }
  const sim::Pose2 delta = relative(odom_ref_, odometry);
  const bool moved = std::hypot(delta.x, delta.y) >= config_.update_min_d_m ||
                     std::abs(delta.yaw) >= config_.update_min_a_rad;
  if (scans.empty() || !(moved || force)) return false;
  const auto t0 = std::chrono::steady_clock::now();
  motionUpdate(delta);
  odom_ref_ = odometry;
  sensorUpdate(scans);
  double sum_w2 = 0.0;
  for (const auto& p : particles_) sum_w2 += p.weight * p.weight;
  const double n_eff = sum_w2 > 0.0 ? 1.0 / sum_w2 : 0.0;
  computeEstimate();
  if (n_eff < config_.resample_ess_fraction * static_cast<double>(particles_.size())) {
    resampleLowVariance();
  }
  // Fit of the estimate: mean beam likelihood relative to a perfect hit.
  if (!beam_points_B_.empty()) {
    const double c = std::cos(mean_.yaw), s = std::sin(mean_.yaw);
    double sum = 0.0;
    for (const auto& b : beam_points_B_) {
      sum += logLikelihoodAt(mean_.x + c * b.x() - s * b.y(), mean_.y + s * b.x() + c * b.y());
    }
    fit_quality_ = std::exp(sum / static_cast<double>(beam_points_B_.size()) - log_best_);
  }
  ++updates_;
  last_update_ms_ =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return true;
}

sim::Pose2 Amcl::estimate() const {
  if (!have_odom_ref_) return mean_;
  return compose(mean_, relative(odom_ref_, odom_latest_));
}

}  // namespace evb::planning
