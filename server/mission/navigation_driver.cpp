// The base's drives: the lasers, AMCL and the navigator stepped once per control tick.
#include "server/mission/navigation_driver.h"

#include "server/mission/mission_log.h"
#include "server/mission/robot_io.h"
#include "sim/profile.h"

namespace evb::mission {

NavigationDriver::NavigationDriver(RobotIo& io, std::shared_ptr<const planning::OccupancyMap> map,
                                   planning::NavigatorConfig config,
                                   NavigationDriverOptions options,
                                   std::shared_ptr<const planning::OccupancyMap> localisation_map)
    : io_(io),
      navigator_(std::move(map), std::move(config), std::move(localisation_map)),
      options_(options) {}

void NavigationDriver::update() {
  const sim::ProfileScope timed(sim::ProfileSection::kNavControl);
  const double t = io_.time();
  if (t + 1e-9 >= next_laser_time_s_) {
    scans_ = io_.scanLasers();
    next_laser_time_s_ = t + options_.laser_period_s;
  }
  const planning::NavUpdate nav = navigator_.update(io_.odometry(), scans_, t);
  if (driving_ && drive_unannounced_ && !navigator_.globalPath().empty()) {
    drive_unannounced_ = false;
    if (on_drive_planned_) {
      on_drive_planned_(navigator_.goal(), navigator_.estimate(), navigator_.globalPath());
    }
  }
  io_.commandBase(nav.cmd_vel);
  if (driving_ && io_.time() - drive_started_s_ > options_.navigation_timeout_s) {
    const sim::Pose2 here = navigator_.estimate();
    const sim::Pose2 goal = navigator_.goal();
    missionLog()->warn(
        "t={:.1f}s: navigation timed out at ({:.3f}, {:.3f}, {:.3f}), goal ({:.3f}, {:.3f}, "
        "{:.3f})",
        io_.time(), here.x, here.y, here.yaw, goal.x, goal.y, goal.yaw);
    navigator_.cancel();
    driving_ = false;
    progress_ = skills::Progress::failed("navigation_timeout");
  }
  if (!driving_) return;
  if (nav.status == planning::NavStatus::kSucceeded) {
    driving_ = false;
    progress_ = skills::Progress::succeeded();
    const sim::Pose2 goal = navigator_.goal(), here = navigator_.estimate();
    missionLog()->debug("t={:.1f}s: arrived, estimate off the goal by {:.3f} m / {:.2f} deg",
                        io_.time(), std::hypot(here.x - goal.x, here.y - goal.y),
                        std::abs(planning::wrapAngle(here.yaw - goal.yaw)) * 180.0 / M_PI);
  } else if (nav.status == planning::NavStatus::kFailed) {
    driving_ = false;
    progress_ = skills::Progress::failed(nav.reason.empty() ? "navigation failed" : nav.reason);
  }
}

void NavigationDriver::start(const sim::Pose2& goal) {
  navigator_.start(goal);
  driving_ = true;
  drive_unannounced_ = true;
  drive_started_s_ = io_.time();
  progress_ = skills::Progress::running();
}

void NavigationDriver::cancel() {
  navigator_.cancel();
  driving_ = false;
  progress_ = skills::Progress{};
}

void NavigationDriver::relocalise(const sim::Pose2& pose, double sigma_xy_m, double sigma_yaw_rad) {
  navigator_.initializePose(pose, sigma_xy_m, sigma_yaw_rad);
}

}  // namespace evb::mission
