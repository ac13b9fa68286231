// Drives the base to a goal: scans the lasers at their rate, localises and plans with the
// navigator, commands the base, and ends the drive when the navigator does or it takes too long.
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "bt/skills/robot.h"
#include "planning/navigator.h"
#include "sim/types.h"

namespace evb::mission {

class RobotIo;

struct NavigationDriverOptions {
  double laser_period_s = 0.08;         // 12.5 Hz
  double navigation_timeout_s = 120.0;  // a drive still going after this long fails
};

/// One drive at a time. `on_drive_planned` hears of each drive once, when its first global path
/// exists (the run's environment answers case B's drives with obstacles).
class NavigationDriver {
 public:
  using DrivePlanned =
      std::function<void(const sim::Pose2& goal, const sim::Pose2& from, const planning::Path2&)>;

  /// `localisation_map`: a finer survey for AMCL (see planning::Navigator); null: `map`.
  NavigationDriver(RobotIo& io, std::shared_ptr<const planning::OccupancyMap> map,
                   planning::NavigatorConfig config, NavigationDriverOptions options,
                   std::shared_ptr<const planning::OccupancyMap> localisation_map = nullptr);

  void setDrivePlannedListener(DrivePlanned listener) { on_drive_planned_ = std::move(listener); }

  /// One control tick: lasers when due, localisation, the base command, the drive's progress.
  void update();

  void start(const sim::Pose2& goal);
  skills::Progress progress() const { return progress_; }
  void cancel();
  bool driving() const { return driving_; }

  /// Re-localises at a known pose (setup and tests, after the base was put there).
  void relocalise(const sim::Pose2& pose, double sigma_xy_m, double sigma_yaw_rad);

  sim::Pose2 estimate() const { return navigator_.estimate(); }
  const planning::Navigator& navigator() const { return navigator_; }
  const std::vector<sim::LaserScan>& lastScans() const { return scans_; }

 private:
  RobotIo& io_;
  planning::Navigator navigator_;
  NavigationDriverOptions options_;
  DrivePlanned on_drive_planned_;
  std::vector<sim::LaserScan> scans_;
  double next_laser_time_s_ = 0.0;
  bool driving_ = false;
  bool drive_unannounced_ = false;  // the drive's first plan has not been told to the listener
  double drive_started_s_ = 0.0;
  skills::Progress progress_;
};

}  // namespace evb::mission
