// TrajectoryTiming: the path becomes a fine grid of points (straight segments plus quadratic
// corner blends); a forward/backward pass gives the fastest path speed that respects the
// velocity limits, the curvature part of the acceleration limits (half of each limit) and the
// tangential part (the other half); the result is resampled at a fixed period.
#include "planning/trajectory_timing.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace evb::planning {
namespace {

struct Grid {
  std::vector<ArmConfig> q;
  std::vector<double> s;   // cumulative joint-space arc length
  std::vector<bool> stop;  // must be passed at rest (unblended corner)
};

void appendPoint(Grid& g, const ArmConfig& q, bool stop) {
  if (!g.q.empty()) {
    const double ds = (q - g.q.back()).norm();
    if (ds < 1e-12) {
      g.stop.back() = g.stop.back() || stop;
      return;
    }
    g.s.push_back(g.s.back() + ds);
  } else {
    g.s.push_back(0.0);
  }
  g.q.push_back(q);
  g.stop.push_back(stop);
}

Grid buildGrid(const std::vector<ArmConfig>& raw, double max_blend, double step) {
  std::vector<ArmConfig> path;
  for (const auto& q : raw)
    if (path.empty() || (q - path.back()).norm() > 1e-9) path.push_back(q);
  Grid g;
  if (path.empty()) return g;
  if (path.size() == 1) {
    appendPoint(g, path[0], true);
    return g;
  }
  const std::size_t m = path.size();
  // Blend reach at every interior corner (0 where it stops or the path is straight).
  std::vector<double> blend(m, 0.0);
  for (std::size_t k = 1; k + 1 < m; ++k) {
    const ArmConfig d_in = path[k] - path[k - 1], d_out = path[k + 1] - path[k];
    const double cos_angle = d_in.normalized().dot(d_out.normalized());
    if (cos_angle > 1.0 - 1e-12) continue;  // straight on: nothing to blend, no need to stop
    blend[k] = std::min({max_blend, 0.5 * d_in.norm(), 0.5 * d_out.norm()});
  }
  appendPoint(g, path[0], true);
  for (std::size_t k = 0; k + 1 < m; ++k) {
    const ArmConfig dir = (path[k + 1] - path[k]).normalized();
    const double len = (path[k + 1] - path[k]).norm();
    // Straight part of the segment between the blends at both ends.
    const double a = blend[k], b = blend[k + 1];
    const ArmConfig from = path[k] + a * dir, to = path[k + 1] - b * dir;
    const double straight = len - a - b;
    const int n = std::max(2, static_cast<int>(std::ceil(straight / step)));
    // After a blend the straight part starts at the blend's end point B.
    for (int i = a > 0.0 ? 0 : 1; i <= n; ++i)
      appendPoint(g, from + (to - from) * (double(i) / n), false);
    if (k + 2 == m) break;
    const bool corner =
        !(std::abs(
              (path[k + 1] - path[k]).normalized().dot((path[k + 2] - path[k + 1]).normalized()) -
              1.0) < 1e-12);
    if (b > 0.0) {
      // Quadratic Bezier from `to` through the corner's control point to the next segment.
      const ArmConfig A = to, C = path[k + 1];
      const ArmConfig B = path[k + 1] + b * (path[k + 2] - path[k + 1]).normalized();
      const int nb = std::max(4, static_cast<int>(std::ceil(2.0 * b / step)));
      for (int i = 1; i < nb; ++i) {
        const double u = double(i) / nb;
        appendPoint(g, (1 - u) * (1 - u) * A + 2 * u * (1 - u) * C + u * u * B, false);
      }
    } else if (corner) {
      g.stop.back() = true;
    }
  }
  g.stop.back() = true;
  return g;
}

}  // namespace

std::vector<ArmConfig> TrajectoryTiming::blendedPath(const std::vector<ArmConfig>& path,
                                                     double max_blend_rad, double step_rad) const {
  return buildGrid(path, max_blend_rad, step_rad).q;
}

namespace {

// The fastest profile on the grid for the given limits, sampled every sample_dt_s.
JointTrajectory profile(const Grid& g, const ArmConfig& v_lim, const ArmConfig& a_lim,
                        double sample_dt_s) {
  JointTrajectory out;
  const std::size_t n = g.q.size();
  constexpr double kInf = std::numeric_limits<double>::infinity();

  // Per interval: direction dq/ds and the largest tangential acceleration of s.
  std::vector<ArmConfig> dir(n - 1);
  std::vector<double> ds(n - 1), sdd_max(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    ds[i] = g.s[i + 1] - g.s[i];
    dir[i] = (g.q[i + 1] - g.q[i]) / ds[i];
    double a = kInf;
    for (int j = 0; j < kArmDof; ++j)
      if (std::abs(dir[i][j]) > 1e-12) a = std::min(a, 0.5 * a_lim[j] / std::abs(dir[i][j]));
    sdd_max[i] = a;
  }
  // Speed limit at each grid point: velocity limits on both adjacent intervals, and the
  // curvature (change of direction) within half of the acceleration limits.
  std::vector<double> v(n, kInf);
  for (std::size_t i = 0; i < n; ++i) {
    if (g.stop[i]) {
      v[i] = 0.0;
      continue;
    }
    for (std::size_t k : {i - 1, i}) {
      if (k >= n - 1) continue;  // (i - 1) wraps for i = 0
      for (int j = 0; j < kArmDof; ++j)
        if (std::abs(dir[k][j]) > 1e-12) v[i] = std::min(v[i], v_lim[j] / std::abs(dir[k][j]));
    }
    if (i > 0 && i + 1 < n) {
      const ArmConfig curvature = (dir[i] - dir[i - 1]) / (0.5 * (ds[i] + ds[i - 1]));
      for (int j = 0; j < kArmDof; ++j)
        if (std::abs(curvature[j]) > 1e-12)
          v[i] = std::min(v[i], std::sqrt(0.5 * a_lim[j] / std::abs(curvature[j])));
    }
  }
  for (std::size_t i = 0; i + 1 < n; ++i)
    v[i + 1] = std::min(v[i + 1], std::sqrt(v[i] * v[i] + 2.0 * sdd_max[i] * ds[i]));
  for (std::size_t i = n - 1; i > 0; --i)
    v[i - 1] = std::min(v[i - 1], std::sqrt(v[i] * v[i] + 2.0 * sdd_max[i - 1] * ds[i - 1]));

  // Time at each grid point under constant path acceleration per interval.
  std::vector<double> t(n, 0.0), acc(n - 1, 0.0);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double vs = v[i] + v[i + 1];
    const double dt = vs > 1e-12 ? 2.0 * ds[i] / vs : 2.0 * std::sqrt(ds[i] / sdd_max[i]);
    acc[i] = (v[i + 1] * v[i + 1] - v[i] * v[i]) / (2.0 * ds[i]);
    t[i + 1] = t[i] + dt;
  }

  const double total = t.back();
  const double dt = sample_dt_s > 0.0 ? sample_dt_s : 0.01;
  const std::size_t samples = static_cast<std::size_t>(std::ceil(total / dt - 1e-9)) + 1;
  std::size_t i = 0;
  for (std::size_t k = 0; k < samples; ++k) {
    const double tk = std::min(total, k * dt);
    while (i + 2 < n && t[i + 1] <= tk) ++i;
    const double tau = tk - t[i];
    const double s = std::clamp(v[i] * tau + 0.5 * acc[i] * tau * tau, 0.0, ds[i]);
    const double sd = std::max(0.0, v[i] + acc[i] * tau);
    out.times_s.push_back(tk);
    out.positions_rad.push_back(g.q[i] + dir[i] * s);
    out.velocities_radps.push_back(k + 1 == samples ? ArmConfig::Zero() : ArmConfig(dir[i] * sd));
  }
  // The last sample is the path's end at rest.
  out.positions_rad.back() = g.q.back();
  return out;
}

// Largest ratio of a sampled (finite-difference) joint acceleration to its limit.
double accelerationRatio(const JointTrajectory& t, const ArmConfig& a_lim) {
  double ratio = 0.0;
  for (std::size_t k = 1; k < t.times_s.size(); ++k) {
    const double dt = t.times_s[k] - t.times_s[k - 1];
    if (dt <= 0.0) continue;
    ratio = std::max(ratio, ((t.velocities_radps[k] - t.velocities_radps[k - 1]).cwiseAbs() / dt)
                                .cwiseQuotient(a_lim)
                                .maxCoeff());
  }
  return ratio;
}

}  // namespace

JointTrajectory TrajectoryTiming::time(const std::vector<ArmConfig>& path,
                                       const TimingOptions& options) const {
  JointTrajectory out;
  const Grid g = buildGrid(path, options.max_blend_rad, options.path_step_rad);
  if (g.q.empty()) return out;
  if (g.q.size() == 1) {
    out.times_s = {0.0};
    out.positions_rad = {g.q[0]};
    out.velocities_radps = {ArmConfig::Zero()};
    return out;
  }
  const ArmConfig v_lim =
      limits_.max_velocity_radps * std::clamp(options.velocity_scale, 1e-3, 1.0);
  const ArmConfig a_lim =
      limits_.max_accel_radps2 * std::clamp(options.acceleration_scale, 1e-3, 1.0);
  // The grid profile bounds the acceleration at grid points; what the controller sees is the
  // sampled trajectory, so check that and tighten the profile's limits if it overshoots.
  ArmConfig a_profile = a_lim;
  for (int attempt = 0; attempt < 5; ++attempt) {
    out = profile(g, v_lim, a_profile, options.sample_dt_s);
    const double ratio = accelerationRatio(out, a_lim);
    if (ratio <= 1.0) break;
    a_profile /= ratio * 1.02;
  }
  return out;
}

}  // namespace evb::planning
