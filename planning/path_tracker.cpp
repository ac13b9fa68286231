// Carrot-following holonomic tracker with speed, acceleration and clearance limits.
#include "planning/path_tracker.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace evb::planning {

namespace {

// The speed from which the base stops in `distance` decelerating at most `decel`, with `gain`
// as the slope at the goal: v = sqrt(2 a d + c^2) - c, c = a / gain. Its deceleration is
// a v / (v + c) < a everywhere (the least of sqrt(2 a d) and gain * d asks 2a where they meet),
// and it reaches the goal in finite time instead of creeping toward it.
double brakingSpeed(double distance, double decel, double gain) {
  const double c = decel / gain;
  return std::sqrt(2.0 * decel * distance + c * c) - c;
}

}  // namespace

PathTracker::PathTracker(PathTrackerConfig config) : config_(config) {}

void PathTracker::reset(const BaseTwist& current) { last_ = current; }

BaseTwist PathTracker::applyLimits(const BaseTwist& desired, double dt_s) {
  const BaseLimits& L = config_.limits;
  BaseTwist out = desired;
  const double v = std::hypot(out.vx, out.vy);
  if (v > L.max_linear_speed_mps) {
    out.vx *= L.max_linear_speed_mps / v;
    out.vy *= L.max_linear_speed_mps / v;
  }
  out.wz = std::clamp(out.wz, -L.max_angular_speed_radps, L.max_angular_speed_radps);
  if (dt_s > 0.0) {
    const double dvx = out.vx - last_.vx, dvy = out.vy - last_.vy;
    const double dv = std::hypot(dvx, dvy), max_dv = L.max_linear_accel_mps2 * dt_s;
    if (dv > max_dv) {
      out.vx = last_.vx + dvx * max_dv / dv;
      out.vy = last_.vy + dvy * max_dv / dv;
    }
    const double max_dw = L.max_angular_accel_radps2 * dt_s;
    out.wz = std::clamp(out.wz, last_.wz - max_dw, last_.wz + max_dw);
  }
  last_ = out;
  return out;
}

BaseTwist PathTracker::stop(double dt_s) { return applyLimits({}, dt_s); }

TrackerOutput PathTracker::compute(const Path2& band, const sim::Pose2& robot, double clearance_m,
                                   double dt_s) {
  TrackerOutput out;
  if (band.empty()) {
    out.cmd = stop(dt_s);
    return out;
  }
  const BaseLimits& L = config_.limits;
  const sim::Pose2& goal = band.back();
  const Eigen::Vector2d p(robot.x, robot.y), g(goal.x, goal.y);
  out.distance_to_goal_m = (g - p).norm();
  out.yaw_error_rad = wrapAngle(goal.yaw - robot.yaw);
  const double speed_now = std::hypot(last_.vx, last_.vy);
  // Inside the tolerance the final-approach law goes on until the base has slowed to the settle
  // speed: braking at the tolerance's edge would leave every stop ~5 cm short of the goal, which
  // at a view point shifts the camera's view by as much.
  if (out.distance_to_goal_m <= config_.xy_tolerance_m &&
      std::abs(out.yaw_error_rad) <= config_.yaw_tolerance_rad &&
      speed_now <= config_.settle_speed_mps) {
    out.cmd = stop(dt_s);
    out.goal_reached = true;
    return out;
  }

  // Remaining arc length along the band (the band starts at the robot).
  double remaining = 0.0;
  for (std::size_t i = 1; i < band.size(); ++i) {
    remaining += std::hypot(band[i].x - band[i - 1].x, band[i].y - band[i - 1].y);
  }
  remaining = std::max(remaining, out.distance_to_goal_m);

  // Carrot: the band point lookahead_m ahead (arc length), or the goal in the final approach;
  // the yaw reference is the band's yaw a little ahead of the robot.
  auto pointAt = [&](double dist, Eigen::Vector2d& pt, double& yaw) {
    double s = 0.0;
    for (std::size_t i = 1; i < band.size(); ++i) {
      const Eigen::Vector2d a(band[i - 1].x, band[i - 1].y), b(band[i].x, band[i].y);
      const double seg = (b - a).norm();
      if (s + seg >= dist && seg > 1e-9) {
        const double t = (dist - s) / seg;
        pt = a + t * (b - a);
        yaw = band[i - 1].yaw + t * wrapAngle(band[i].yaw - band[i - 1].yaw);
        return;
      }
      s += seg;
    }
    pt = g;
    yaw = goal.yaw;
  };
  Eigen::Vector2d carrot = g;
  double carrot_yaw = goal.yaw;
  if (remaining > config_.final_approach_m) {
    double unused;
    const double look =
        clearance_m < config_.slow_clearance_m ? config_.tight_lookahead_m : config_.lookahead_m;
    pointAt(look, carrot, unused);
    Eigen::Vector2d unused_pt;
    pointAt(config_.yaw_lookahead_m, unused_pt, carrot_yaw);
  }

  // Speed: limit, braking distance, final approach gain, obstacle clearance, and rotation
  // coupling (the base should not outrun its yaw profile).
  const double decel = config_.decel_fraction * L.max_linear_accel_mps2;
  double v = L.max_linear_speed_mps;
  v = std::min(v, brakingSpeed(remaining, decel, config_.position_gain));
  const double c_lo = config_.stop_clearance_m, c_hi = config_.slow_clearance_m;
  const double slow = std::clamp((clearance_m - c_lo) / (c_hi - c_lo), 0.0, 1.0);
  v = std::min(v, L.max_linear_speed_mps *
                      (config_.min_slow_factor + (1.0 - config_.min_slow_factor) * slow));
  const double yaw_err = wrapAngle(carrot_yaw - robot.yaw);
  const Eigen::Vector2d to_carrot = carrot - p;
  const double d_carrot = to_carrot.norm();
  if (std::abs(yaw_err) > 0.02 && remaining > config_.final_approach_m) {
    v = std::min(
        v, std::max(0.05, config_.yaw_lookahead_m * L.max_angular_speed_radps / std::abs(yaw_err)));
    if (clearance_m < c_hi) {
      // Tight: the footprint only fits at the planned yaw, so turn before translating.
      v = std::min(v, L.max_linear_speed_mps *
                          std::max(0.05, 1.0 - std::abs(yaw_err) / config_.tight_yaw_error_rad));
    }
  }
  Eigen::Vector2d v_W = Eigen::Vector2d::Zero();
  if (d_carrot > 1e-6) v_W = to_carrot / d_carrot * std::min(v, d_carrot / std::max(dt_s, 1e-3));

  // Yaw rate: the braking profile of the yaw error (it stops at the target yaw).
  const double alpha = config_.decel_fraction * L.max_angular_accel_radps2;
  const double wz =
      std::copysign(brakingSpeed(std::abs(yaw_err), alpha, config_.yaw_gain), yaw_err);

  const double c = std::cos(robot.yaw), s = std::sin(robot.yaw);
  BaseTwist desired{c * v_W.x() + s * v_W.y(), -s * v_W.x() + c * v_W.y(), wz};
  out.cmd = applyLimits(desired, dt_s);
  return out;
}

}  // namespace evb::planning
