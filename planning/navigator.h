// NavigateTo (the paper's Algorithm 1) as a library call that steps with the simulation: AMCL
// localisation, costmap from the lasers, A* global plan, elastic band, holonomic path tracking,
// replanning on blockage, SUCCESS on the estimate within tolerance or FAILURE with a reason.
#pragma once

#include <map>
#include <memory>
#include <span>
#include <string>

#include "planning/amcl.h"
#include "planning/astar.h"
#include "planning/costmap.h"
#include "planning/elastic_band.h"
#include "planning/nav_types.h"
#include "planning/path_tracker.h"

namespace evb::planning {

struct NavigatorConfig {
  NavRobotParams robot;
  CostmapConfig costmap;  // footprint is taken from robot
  AStarConfig astar;
  ElasticBandConfig band;
  PathTrackerConfig tracker;  // limits and tolerances are taken from here and robot
  AmclConfig amcl;
  double xy_tolerance_m = 0.05;
  double yaw_tolerance_rad = 3.0 * M_PI / 180.0;
  double blocked_timeout_s = 30.0;  // FAILURE "blocked" after no path this long (people step aside)
  double replan_interval_s = 0.5;   // retry period while blocked
  double progress_epsilon_m = 0.10;     // remaining distance must shrink this much ...
  double no_progress_timeout_s = 30.0;  // ... within this time, else FAILURE "blocked"
  double lost_std_m = 0.5;              // FAILURE "localisation_lost" above this position std dev
  double lost_fit_quality = 0.15;       // ... or when the scans fit the map this badly
  double lost_time_s = 2.0;             // ... for this long
  double safety_horizon_s = 0.8;        // the command is rolled out this long against the costmap
  double safety_padding_m = 0.036;      // footprint padding of that check (planning uses more)
  double recovery_keep_radius_m = 5.0;  // a failed plan forgets laser marks farther than this
  double forget_far_marks_after_s = 10.0;  // blocked this long: forget marks beyond ...
  double escape_keep_radius_m = 1.5;       // ... this (also what an escape keeps)
  double settle_timeout_s = 2.0;           // inside the goal tolerance this long: stop where it is
  double stuck_replan_s = 1.0;  // held by the safety check this long: plan again from here
  int max_escapes =
      2;  // no progress, or no path from here: back away from the nearest obstacle ...
  double escape_time_s = 3.0;  // ... for this long, this many times per goal, then fail
  double escape_speed_mps = 0.15;
};

enum class NavStatus { kIdle, kRunning, kSucceeded, kFailed };

/// What each control tick returns: the status, the base command and, on failure, why
/// ("no_path", "blocked", "localisation_lost", "goal_in_collision", "not_localised").
struct NavUpdate {
  NavStatus status = NavStatus::kIdle;
  BaseTwist cmd_vel;
  std::string reason;
};

/// Counters for logs and benchmarks.
struct NavStats {
  int global_plans = 0;
  int replans = 0;  // plans after the first of a goal
  int band_breaks = 0;
  double last_plan_ms = 0.0;
  double max_band_ms = 0.0;
  double time_blocked_s = 0.0;
  int safety_stops = 0;  // ticks on which the rollout check had to slow or stop the base
  int escapes = 0;       // times the base backed away from an obstacle after making no progress
};

/// One navigation goal at a time, stepped by update() from simulated time. Guarantees: commands
/// obey the base limits; it drives on the AMCL estimate only; SUCCESS means the estimate is within
/// tolerance of the goal and the base has stopped; every FAILURE carries a reason. Localisation and
/// the costmap keep running while idle. Not thread-safe.
class Navigator {
 public:
  /// `map` is what the costmap and the planner work on. AMCL's likelihood field is built from
  /// `localisation_map` when given: a finer survey of the same static scene. The field is only as
  /// true as the map's cells, and a face that is not on a cell boundary shows up to a cell off.
  Navigator(std::shared_ptr<const OccupancyMap> map, NavigatorConfig config = {},
            std::shared_ptr<const OccupancyMap> localisation_map = nullptr);

  /// Initialises AMCL at the (known, uncertain) start pose.
  void initializePose(const sim::Pose2& pose, double sigma_xy_m = 0.05,
                      double sigma_yaw_rad = 0.03);
  /// Starts (or replaces) a goal; the next update() plans.
  void start(const sim::Pose2& goal);
  /// Abandons the goal; the next update() decelerates and reports kIdle.
  void cancel();
  /// One control tick: odometry (odom frame), the latest scans (already-seen ones are skipped by
  /// their time stamp), and the simulated time.
  NavUpdate update(const sim::Pose2& odometry, std::span<const sim::LaserScan> scans,
                   double time_s);

  NavStatus status() const { return status_; }
  const std::string& reason() const { return reason_; }
  const sim::Pose2& goal() const { return goal_; }
  sim::Pose2 estimate() const { return amcl_.estimate(); }
  const Path2& globalPath() const { return global_path_; }
  const ElasticBand& band() const { return band_; }
  const Costmap& costmap() const { return costmap_; }
  const Amcl& amcl() const { return amcl_; }
  const NavStats& stats() const { return stats_; }
  const NavigatorConfig& config() const { return config_; }

 private:
  enum class Phase { kIdle, kPlan, kTrack, kBlocked, kEscape, kDone };
  NavUpdate finish(NavStatus status, const std::string& reason, double dt);
  bool plan(double time_s);
  /// Starts backing away along the costmap's clearance gradient (counts one escape).
  NavUpdate beginEscape(double time_s, const sim::Pose2& est, double dt);
  /// Scales the command down (to a stop if needed) until its rollout keeps the footprint free.
  BaseTwist safeCommand(const BaseTwist& cmd, const sim::Pose2& est, double dt,
                        const BaseTwist& prev);

  NavigatorConfig config_;
  std::shared_ptr<const OccupancyMap> map_;
  Costmap costmap_;
  Costmap static_costmap_;  // static layer only: tells "no path at all" from "blocked"
  AStar astar_;
  ElasticBand band_;
  PathTracker tracker_;
  Amcl amcl_;

  NavStatus status_ = NavStatus::kIdle;
  Phase phase_ = Phase::kIdle;
  std::string reason_;
  sim::Pose2 goal_;
  Path2 global_path_;
  std::map<std::string, double> last_scan_time_;
  double last_time_s_ = -1.0;
  double blocked_since_s_ = -1.0;
  double last_replan_s_ = -1e9;
  double progress_ref_m_ = 1e30;
  double progress_time_s_ = 0.0;
  double lost_since_s_ = -1.0;
  double unsafe_since_s_ = -1.0;
  bool first_plan_ = true;
  int escapes_ = 0;
  double escape_until_s_ = 0.0;
  double within_tolerance_since_s_ = -1.0;
  std::string failure_detail_;    // which watchdog failed the goal, for the log
  std::string last_plan_reason_;  // A*'s reason on the latest plan ("" when it found a path)
  NavStats stats_;
};

}  // namespace evb::planning
