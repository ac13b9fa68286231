// PathTracker: the holonomic controller's stop at the goal, on a perfectly executed base (the
// command integrated as given), so only the control law is measured.
#include "planning/path_tracker.h"

#include <gtest/gtest.h>

#include <cmath>

namespace evb::planning {
namespace {

struct Approach {
  double time_s = 0.0;  // simulated, until the tracker reports the goal reached
  double max_overshoot_m = 0.0;
  double final_error_m = 0.0;
  double final_yaw_error_rad = 0.0;
  double max_braking_mps2 = 0.0;  // of the commanded linear speed
  bool reached = false;
};

// Drives from the origin (at rest) to `goal` along the straight band, 100 Hz.
Approach drive(const sim::Pose2& goal) {
  PathTracker tracker;
  sim::Pose2 robot{0.0, 0.0, 0.0};
  const double dt = 0.01;
  const Eigen::Vector2d direction = Eigen::Vector2d(goal.x, goal.y).normalized();
  const double length = std::hypot(goal.x, goal.y);
  Approach result;
  double speed = 0.0;
  for (int tick = 0; tick < 3000; ++tick) {
    const Path2 band{robot, goal};
    const TrackerOutput out = tracker.compute(band, robot, 1.0, dt);
    if (out.goal_reached) {
      result.reached = true;
      break;
    }
    const double new_speed = std::hypot(out.cmd.vx, out.cmd.vy);
    result.max_braking_mps2 = std::max(result.max_braking_mps2, (speed - new_speed) / dt);
    speed = new_speed;
    const double c = std::cos(robot.yaw), s = std::sin(robot.yaw);
    robot.x += (c * out.cmd.vx - s * out.cmd.vy) * dt;
    robot.y += (s * out.cmd.vx + c * out.cmd.vy) * dt;
    robot.yaw += out.cmd.wz * dt;
    result.time_s += dt;
    const double along = Eigen::Vector2d(robot.x, robot.y).dot(direction);
    result.max_overshoot_m = std::max(result.max_overshoot_m, along - length);
  }
  result.final_error_m = std::hypot(goal.x - robot.x, goal.y - robot.y);
  result.final_yaw_error_rad = std::abs(std::remainder(goal.yaw - robot.yaw, 2.0 * M_PI));
  return result;
}

TEST(PathTracker, StopsAtTheGoalInLittleMoreThanItsBrakingTime) {
  // 1 m at 0.9 m/s and 2 m/s^2 (braking at 0.6 of it) takes 1.7 s at the least; it takes 2.3 s.
  // A slow exponential approach (v = 1.2 d) took 3.3 s, 2.8 s of it creeping over the last 75 cm.
  const Approach a = drive({1.0, 0.0, 0.0});
  ASSERT_TRUE(a.reached);
  EXPECT_LT(a.time_s, 2.4);
  EXPECT_GT(a.time_s, 1.6);
  EXPECT_LT(a.final_error_m, 0.015);  // a view point's image moves by as much
  EXPECT_LT(a.max_overshoot_m, 0.01);
  // It brakes no harder than the plan's share of the limit (0.6 of 2 m/s^2): a part in the
  // cup rides every stop.
  EXPECT_LT(a.max_braking_mps2, 1.2 + 1e-6);
}

TEST(PathTracker, AShortHopAlsoEndsWithoutCreeping) {
  const Approach a = drive({0.0, 0.3, 0.0});
  ASSERT_TRUE(a.reached);
  EXPECT_LT(a.time_s, 1.4);
  EXPECT_LT(a.final_error_m, 0.015);
  EXPECT_LT(a.max_overshoot_m, 0.01);
}

TEST(PathTracker, ATurnOnTheSpotEndsWithinTheYawTolerance) {
  // A quarter turn is 3.9 s at 0.4 rad/s, plus speeding up and slowing down.
  const Approach a = drive({0.0, 1e-4, M_PI / 2});
  ASSERT_TRUE(a.reached);
  EXPECT_LT(a.time_s, 5.2);
  EXPECT_LE(a.final_yaw_error_rad, PathTrackerConfig{}.yaw_tolerance_rad);
}

}  // namespace
}  // namespace evb::planning
