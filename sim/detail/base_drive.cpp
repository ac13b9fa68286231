// The base's velocity controller, its prescribed segment and the seeded odometry drift.
#include "sim/detail/base_drive.h"

#include <algorithm>
#include <cmath>

namespace evb::sim::detail {

namespace {

double wrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

}  // namespace

BaseDrive::BaseDrive(const BaseLimits& limits, const OdometryNoise& noise, std::uint64_t seed)
    : limits_(limits), noise_(noise), rng_(seed) {}

void BaseDrive::setPose(const Pose2& pose, double now_s) {
  pose_[0] = pose.x;
  pose_[1] = pose.y;
  pose_[2] = pose.yaw;
  for (double& v : vel_W_) v = 0.0;
  segment_ = BaseSegment{};
  segment_.t0 = now_s;
  for (int i = 0; i < 3; ++i) segment_.p0[i] = pose_[i];
  odometry_ = pose;
}

void BaseDrive::updateSegment(double now_s, double h_s) {
  const BaseLimits& lim = limits_;
  double c = std::cos(pose_[2]), sn = std::sin(pose_[2]);
  // Current body-frame velocity.
  double vbx = c * vel_W_[0] + sn * vel_W_[1];
  double vby = -sn * vel_W_[0] + c * vel_W_[1];
  double tx = cmd_.vx, ty = cmd_.vy,
         tw = std::clamp(cmd_.wz, -lim.max_angular_speed_radps, lim.max_angular_speed_radps);
  double sp = std::hypot(tx, ty);
  if (sp > lim.max_linear_speed_mps) {
    tx *= lim.max_linear_speed_mps / sp;
    ty *= lim.max_linear_speed_mps / sp;
  }
  double dx = tx - vbx, dy = ty - vby, dn = std::hypot(dx, dy),
         dmax = lim.max_linear_accel_mps2 * h_s;
  if (dn > dmax) {
    dx *= dmax / dn;
    dy *= dmax / dn;
  }
  double dw = std::clamp(tw - vel_W_[2], -lim.max_angular_accel_radps2 * h_s,
                         lim.max_angular_accel_radps2 * h_s);
  segment_.t0 = now_s;
  for (int i = 0; i < 3; ++i) {
    segment_.p0[i] = pose_[i];
    segment_.v0[i] = vel_W_[i];
  }
  segment_.a[0] = (c * dx - sn * dy) / h_s;
  segment_.a[1] = (sn * dx + c * dy) / h_s;
  segment_.a[2] = dw / h_s;
}

void BaseDrive::advance(double t1_s) {
  double p[3], v[3];
  segment_.eval(t1_s, p, v, nullptr);
  double dxw = p[0] - pose_[0], dyw = p[1] - pose_[1], dth = p[2] - pose_[2];
  double c = std::cos(pose_[2]), sn = std::sin(pose_[2]);
  double dxb = c * dxw + sn * dyw, dyb = -sn * dxw + c * dyw;
  for (int i = 0; i < 3; ++i) {
    pose_[i] = p[i];
    vel_W_[i] = v[i];
  }
  // Odometry: the true body-frame increment with seeded random-walk noise.
  double ds = std::hypot(dxb, dyb);
  if (ds > 0.0 || dth != 0.0) {
    const OdometryNoise& nz = noise_;
    double sl = nz.linear_per_m * std::sqrt(ds);
    double sa = std::sqrt(nz.angular_per_rad * nz.angular_per_rad * std::abs(dth) +
                          nz.angular_per_m * nz.angular_per_m * ds);
    double ex = sl * normal_(rng_), ey = sl * normal_(rng_), eth = sa * normal_(rng_);
    double oc = std::cos(odometry_.yaw), os = std::sin(odometry_.yaw);
    odometry_.x += oc * (dxb + ex) - os * (dyb + ey);
    odometry_.y += os * (dxb + ex) + oc * (dyb + ey);
    odometry_.yaw = wrapAngle(odometry_.yaw + dth + eth);
  }
}

Pose2 BaseDrive::truePose() const { return Pose2{pose_[0], pose_[1], wrapAngle(pose_[2])}; }

BaseTwist BaseDrive::bodyVelocity() const {
  const double* v = vel_W_;
  double c = std::cos(pose_[2]), s = std::sin(pose_[2]);
  return BaseTwist{c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]};
}

bool BaseDrive::moving() const {
  return std::abs(vel_W_[0]) + std::abs(vel_W_[1]) + std::abs(vel_W_[2]) > 0.0;
}

}  // namespace evb::sim::detail
