// Building the arm's spline: validation, clamping to the joint limits, the start from where the arm
// is now, and the finite-difference velocities when the trajectory gives none.
#include "sim/detail/arm_motion.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "sim/detail/world_log.h"

namespace evb::sim::detail {

ArmMotion::ArmMotion(const RobotModel& robot)
    : n_arm_(robot.armJoints().size()),
      lower_rad_(robot.armLower()),
      upper_rad_(robot.armUpper()),
      max_velocity_radps_(robot.armMaxVelocity()) {}

void ArmMotion::setPositions(const std::vector<double>& q_rad, double now_s) {
  if (q_rad.size() != n_arm_)
    throw std::invalid_argument("setArmPositions: expected " + std::to_string(n_arm_) +
                                " joint values");
  spline_ = ArmSpline{};
  spline_.lower = lower_rad_;
  spline_.upper = upper_rad_;
  std::vector<double> qc(n_arm_);
  for (std::size_t j = 0; j < n_arm_; ++j)
    qc[j] = std::clamp(q_rad[j], spline_.lower[j], spline_.upper[j]);
  spline_.t = {now_s};
  spline_.q = {qc};
  spline_.v = {std::vector<double>(n_arm_, 0.0)};
}

std::vector<double> ArmMotion::at(double t_s, int order) const {
  std::vector<double> v[3] = {std::vector<double>(n_arm_), std::vector<double>(n_arm_),
                              std::vector<double>(n_arm_)};
  spline_.eval(t_s, v[0].data(), v[1].data(), v[2].data());
  return v[order];
}

void ArmMotion::setTrajectory(const JointTrajectory& tr, double now_s) {
  const std::size_t n = tr.times_s.size();
  if (n == 0 || tr.positions_rad.size() != n)
    throw std::invalid_argument(
        "setArmTrajectory: times and positions differ in length or are empty");
  if (!tr.velocities_radps.empty() && tr.velocities_radps.size() != n)
    throw std::invalid_argument("setArmTrajectory: velocities must be empty or one per point");
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0 && !(tr.times_s[i] > tr.times_s[i - 1]))
      throw std::invalid_argument("setArmTrajectory: times must increase strictly");
    if (tr.times_s[i] < 0.0) throw std::invalid_argument("setArmTrajectory: negative time");
  }
  const double t0 = now_s;
  ArmSpline s;
  s.lower = lower_rad_;
  s.upper = upper_rad_;
  if (tr.times_s[0] > 1e-9) {  // start from where the arm is now
    s.t.push_back(t0);
    s.q.push_back(at(t0, 0));
    s.v.push_back(at(t0, 1));
  }
  for (std::size_t i = 0; i < n; ++i) {
    s.t.push_back(t0 + tr.times_s[i]);
    std::vector<double> q(tr.positions_rad[i].data(), tr.positions_rad[i].data() + kArmDof);
    for (std::size_t j = 0; j < n_arm_; ++j) q[j] = std::clamp(q[j], s.lower[j], s.upper[j]);
    s.q.push_back(q);
  }
  const std::size_t m = s.t.size();
  const std::size_t offset = m - n;  // 1 when the current position was prepended
  s.v.resize(m);
  for (std::size_t i = offset; i < m; ++i) {
    if (!tr.velocities_radps.empty()) {
      const ArmConfig& v = tr.velocities_radps[i - offset];
      s.v[i] = std::vector<double>(v.data(), v.data() + kArmDof);
    } else if (i == 0 || i + 1 == m) {
      s.v[i] = std::vector<double>(n_arm_, 0.0);  // rest at both ends
    } else {
      s.v[i].resize(n_arm_);
      for (std::size_t j = 0; j < n_arm_; ++j) {
        s.v[i][j] = (s.q[i + 1][j] - s.q[i - 1][j]) / (s.t[i + 1] - s.t[i - 1]);
      }
    }
  }
  auto cur = at(t0, 0);
  if (offset == 0) {
    double jump = 0;
    for (std::size_t j = 0; j < n_arm_; ++j) jump = std::max(jump, std::abs(cur[j] - s.q[0][j]));
    if (jump > 1e-3)
      worldLogger()->warn("arm trajectory starts {:.4f} rad away from the current position", jump);
  }
  const std::vector<double>& vmax = max_velocity_radps_;
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = 0; j < n_arm_; ++j) {
      if (std::abs(s.v[i][j]) > vmax[j] * 1.001) {
        worldLogger()->warn(
            "arm trajectory point {} joint {} velocity {:.3f} exceeds the limit {:.3f}", i, j + 1,
            s.v[i][j], vmax[j]);
      }
    }
  }
  spline_ = std::move(s);
}

}  // namespace evb::sim::detail
