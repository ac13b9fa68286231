// The mobile base's drive: a velocity controller that ramps to the commanded body twist within the
// speed and acceleration limits, the segment the base's prescribed motion follows over each control
// period, and the dead-reckoned odometry with seeded drift.
#pragma once

#include <cstdint>
#include <random>

#include "sim/robot_model.h"
#include "sim/types.h"

namespace evb::sim::detail {

/// The base's reference over one control period: constant world-frame acceleration, so Simbody
/// gets a smooth prescribed position, velocity and acceleration at any time inside the period.
struct BaseSegment {
  double t0 = 0.0;
  double p0[3] = {0, 0, 0};  // x, y, yaw
  double v0[3] = {0, 0, 0};  // world-frame vx, vy, yaw rate
  double a[3] = {0, 0, 0};
  void eval(double t, double* q, double* qd, double* qdd) const {
    double tau = t - t0;
    for (int i = 0; i < 3; ++i) {
      if (q) q[i] = p0[i] + v0[i] * tau + 0.5 * a[i] * tau * tau;
      if (qd) qd[i] = v0[i] + a[i] * tau;
      if (qdd) qdd[i] = a[i];
    }
  }
};

class BaseDrive {
 public:
  /// The odometry noise is drawn from a generator seeded with the World's seed (and nothing else
  /// draws from it), so a run's drift is reproducible.
  BaseDrive(const BaseLimits& limits, const OdometryNoise& noise, std::uint64_t seed);

  void setCommand(const BaseTwist& command) { cmd_ = command; }
  const BaseTwist& command() const { return cmd_; }
  /// Teleports the base to pose at now_s: at rest, and the odometry restarts at the pose.
  void setPose(const Pose2& pose, double now_s);

  /// One control period of the velocity controller from now_s: the segment to follow for h_s.
  void updateSegment(double now_s, double h_s);
  /// Moves the base along the segment to t1_s and dead-reckons the increment with noise.
  void advance(double t1_s);

  const BaseSegment& segment() const { return segment_; }
  Pose2 truePose() const;          // yaw wrapped to (-pi, pi]
  BaseTwist bodyVelocity() const;  // true body-frame velocity
  const Pose2& odometry() const { return odometry_; }
  const double* pose() const { return pose_; }  // x, y, yaw (yaw not wrapped)
  /// The base has any velocity at all (a moving base wakes the parts its links come near).
  bool moving() const;

 private:
  BaseLimits limits_;
  OdometryNoise noise_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  BaseTwist cmd_;
  double pose_[3] = {0, 0, 0};
  double vel_W_[3] = {0, 0, 0};  // world-frame vx, vy, yaw rate
  BaseSegment segment_;
  Pose2 odometry_;
};

}  // namespace evb::sim::detail
