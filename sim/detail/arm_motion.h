// The arm's reference motion: a cubic Hermite spline through timed joint positions (absolute sim
// times) that the arm's prescribed mobilizers follow, and its checked construction from a
// JointTrajectory or a single configuration.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

#include "sim/robot_model.h"
#include "sim/types.h"

namespace evb::sim::detail {

/// The spline itself. Before the first and after the last point it holds the end position; the
/// joint limits are hard stops (position clamped, velocity and acceleration zero there).
struct ArmSpline {
  std::vector<double> t;
  std::vector<std::vector<double>> q, v;
  std::vector<double> lower, upper;

  double endTime() const { return t.empty() ? 0.0 : t.back(); }
  void eval(double time, double* qo, double* qdo, double* qddo) const {
    const std::size_t n = q.front().size();
    if (t.size() == 1 || time <= t.front() || time >= t.back()) {
      const auto& qq = time <= t.front() ? q.front() : q.back();
      for (std::size_t j = 0; j < n; ++j) {
        if (qo) qo[j] = qq[j];
        if (qdo) qdo[j] = 0.0;
        if (qddo) qddo[j] = 0.0;
      }
      return;
    }
    std::size_t k = std::upper_bound(t.begin(), t.end(), time) - t.begin() - 1;
    double h = t[k + 1] - t[k], s = (time - t[k]) / h;
    double h00 = 2 * s * s * s - 3 * s * s + 1, h10 = s * s * s - 2 * s * s + s;
    double h01 = -2 * s * s * s + 3 * s * s, h11 = s * s * s - s * s;
    double d00 = (6 * s * s - 6 * s) / h, d10 = 3 * s * s - 4 * s + 1,
           d01 = (-6 * s * s + 6 * s) / h, d11 = 3 * s * s - 2 * s;
    double e00 = (12 * s - 6) / (h * h), e10 = (6 * s - 4) / h, e01 = (-12 * s + 6) / (h * h),
           e11 = (6 * s - 2) / h;
    for (std::size_t j = 0; j < n; ++j) {
      double p0 = q[k][j], p1 = q[k + 1][j], m0 = v[k][j] * h, m1 = v[k + 1][j] * h;
      double pos = h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1;
      double vel = d00 * p0 + d10 * m0 / h + d01 * p1 + d11 * m1 / h;
      double acc = e00 * p0 + e10 * m0 / h + e01 * p1 + e11 * m1 / h;
      if (pos < lower[j] || pos > upper[j]) {  // joint limits are hard stops
        pos = std::clamp(pos, lower[j], upper[j]);
        vel = acc = 0.0;
      }
      if (qo) qo[j] = pos;
      if (qdo) qdo[j] = vel;
      if (qddo) qddo[j] = acc;
    }
  }
};

class ArmMotion {
 public:
  /// Copies the joint count and limits from the robot. No motion until setPositions (eval on an
  /// empty spline is undefined).
  explicit ArmMotion(const RobotModel& robot);

  /// Holds q (clamped to the limits) from now_s on. Throws std::invalid_argument for a wrong size.
  void setPositions(const std::vector<double>& q_rad, double now_s);
  /// Replaces the motion by the trajectory, its times counted from now_s (see World's contract).
  void setTrajectory(const JointTrajectory& tr, double now_s);

  /// Positions (order 0), velocities (1) or accelerations (2) at t_s.
  std::vector<double> at(double t_s, int order) const;
  const ArmSpline& spline() const { return spline_; }
  double endTime() const { return spline_.endTime(); }

 private:
  std::size_t n_arm_;
  std::vector<double> lower_rad_, upper_rad_, max_velocity_radps_;
  ArmSpline spline_;
};

}  // namespace evb::sim::detail
