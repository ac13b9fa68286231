// The NavigateTo loop: localise, update the costmap, plan, deform the band, track, judge.
#include "planning/navigator.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "sim/profile.h"

namespace evb::planning {
namespace {

CostmapConfig withFootprint(CostmapConfig c, const Footprint& f) {
  c.footprint = f;
  return c;
}

std::shared_ptr<spdlog::logger> logger() {
  static auto log = [] {
    auto existing = spdlog::get("planning");
    return existing ? existing : spdlog::default_logger();
  }();
  return log;
}

}  // namespace

Navigator::Navigator(std::shared_ptr<const OccupancyMap> map, NavigatorConfig config,
                     std::shared_ptr<const OccupancyMap> localisation_map)
    : config_(config),
      map_(map),
      costmap_(map, withFootprint(config.costmap, config.robot.footprint)),
      static_costmap_(map, withFootprint(config.costmap, config.robot.footprint)),
      astar_(config.astar),
      band_(config.band),
      tracker_([&] {
        PathTrackerConfig t = config.tracker;
        t.limits = config.robot.limits;
        t.xy_tolerance_m = config.xy_tolerance_m;
        t.yaw_tolerance_rad = config.yaw_tolerance_rad;
        return t;
      }()),
      amcl_(localisation_map ? localisation_map : map, [&] {
        AmclConfig amcl = config.amcl;
        // A fine map needs no finer field (the upsampling only smooths a coarse map's steps).
        if (localisation_map) amcl.likelihood_upsample = 1;
        return amcl;
      }()) {}

void Navigator::initializePose(const sim::Pose2& pose, double sigma_xy_m, double sigma_yaw_rad) {
  amcl_.initialize(pose, sigma_xy_m, sigma_yaw_rad);
}

void Navigator::start(const sim::Pose2& goal) {
  goal_ = goal;
  status_ = NavStatus::kRunning;
  phase_ = Phase::kPlan;
  reason_.clear();
  global_path_.clear();
  band_.clear();
  blocked_since_s_ = -1.0;
  progress_ref_m_ = 1e30;
  progress_time_s_ = last_time_s_;
  lost_since_s_ = -1.0;
  first_plan_ = true;
  escapes_ = 0;
  within_tolerance_since_s_ = -1.0;
  failure_detail_.clear();
  last_plan_reason_.clear();
  stats_ = {};
}

void Navigator::cancel() {
  if (status_ == NavStatus::kRunning) status_ = NavStatus::kIdle;
  phase_ = Phase::kIdle;
  band_.clear();
}

NavUpdate Navigator::finish(NavStatus status, const std::string& reason, double dt) {
  status_ = status;
  reason_ = reason;
  phase_ = Phase::kDone;
  NavUpdate out;
  out.status = status;
  out.reason = reason;
  out.cmd_vel = tracker_.stop(dt);
  if (status == NavStatus::kFailed) {
    const sim::Pose2 est = amcl_.estimate();
    logger()->info(
        "navigation to ({:.2f}, {:.2f}, {:.2f}) failed at ({:.2f}, {:.2f}, {:.2f}): {} ({}; last "
        "plan: {})",
        goal_.x, goal_.y, goal_.yaw, est.x, est.y, est.yaw, reason, failure_detail_,
        last_plan_reason_.empty() ? "ok" : last_plan_reason_);
  }
  return out;
}

NavUpdate Navigator::beginEscape(double time_s, const sim::Pose2& est, double dt) {
  ++escapes_;
  ++stats_.escapes;
  // Marks the lasers no longer see may be what holds the base: keep only the near ones.
  costmap_.clearObstaclesFartherThan(est.x, est.y, config_.escape_keep_radius_m);
  phase_ = Phase::kEscape;
  escape_until_s_ = time_s + config_.escape_time_s;
  progress_time_s_ = time_s;
  NavUpdate out;
  out.status = NavStatus::kRunning;
  out.cmd_vel = tracker_.stop(dt);
  return out;
}

bool Navigator::plan(double time_s) {
  const sim::ProfileScope timed(sim::ProfileSection::kNavPlanning);
  const auto t0 = std::chrono::steady_clock::now();
  const sim::Pose2 start = amcl_.estimate();
  PlanResult r = astar_.plan(costmap_, start, goal_);
  if (!r.ok && r.reason != "start_out_of_map" && r.reason != "goal_out_of_map") {
    // Recovery (as ROS's clear-costmap): laser marks far from the robot may be stale, e.g. an
    // obstacle that has gone from where no beam has looked since. Keep what is near (beyond the
    // band's horizon) and try again.
    costmap_.clearObstaclesFartherThan(start.x, start.y, config_.recovery_keep_radius_m);
    r = astar_.plan(costmap_, start, goal_);
    if (r.reason == "goal_in_collision" && !static_costmap_.footprintCollides(goal_)) {
      // Marks on the goal that the lasers cannot check from here: drop them; if the obstacle is
      // real the lasers mark it again on the way and the band breaks there.
      costmap_.clearObstaclesNear(goal_.x, goal_.y,
                                  config_.robot.footprint.circumscribedRadius() + 0.2);
      r = astar_.plan(costmap_, start, goal_);
    }
  }
  stats_.last_plan_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ++stats_.global_plans;
  if (!first_plan_) ++stats_.replans;
  first_plan_ = false;
  last_replan_s_ = time_s;
  last_plan_reason_ = r.reason;
  if (!r.ok) {
    reason_ = r.reason;
    return false;
  }
  global_path_ = std::move(r.path);
  band_.setPath(global_path_, costmap_);
  return true;
}

BaseTwist Navigator::safeCommand(const BaseTwist& cmd, const sim::Pose2& est, double dt,
                                 const BaseTwist& prev) {
  // Roll the command out from the current velocity (ramping within the acceleration limits) and
  // check the real footprint along it: the band is checked at its bubbles' yaws, but the base's
  // actual yaw and position lag behind them.
  const BaseLimits& L = config_.robot.limits;
  const double pad = config_.safety_padding_m;
  const double clearance_now = costmap_.footprintClearance(est);
  const bool start_free = !costmap_.footprintCollides(est, pad);
  auto unsafe = [&](const BaseTwist& c) {
    const double step = 0.1;
    sim::Pose2 p = est;
    BaseTwist v = prev;
    for (double t = step; t <= config_.safety_horizon_s + 1e-9; t += step) {
      const double dvx = c.vx - v.vx, dvy = c.vy - v.vy, dv = std::hypot(dvx, dvy);
      const double k =
          dv > L.max_linear_accel_mps2 * step ? L.max_linear_accel_mps2 * step / dv : 1.0;
      v.vx += k * dvx;
      v.vy += k * dvy;
      v.wz += std::clamp(c.wz - v.wz, -L.max_angular_accel_radps2 * step,
                         L.max_angular_accel_radps2 * step);
      const double cy = std::cos(p.yaw), sy = std::sin(p.yaw);
      p.x += (cy * v.vx - sy * v.vy) * step;
      p.y += (sy * v.vx + cy * v.vy) * step;
      p.yaw = wrapAngle(p.yaw + v.wz * step);
      if (start_free) {
        if (costmap_.footprintCollides(p, pad)) return true;
      } else if (costmap_.footprintClearance(p) < clearance_now - 1e-3) {
        return true;  // already touching: only motions that open the clearance are allowed
      }
    }
    return false;
  };
  if (!unsafe(cmd)) return cmd;
  ++stats_.safety_stops;
  tracker_.reset(prev);
  // Slower first; then translating without turning (in a tight spot the turn is often what
  // collides, and moving along the band opens room for it); then turning in place; else stop.
  const BaseTwist fallbacks[] = {{cmd.vx * 0.5, cmd.vy * 0.5, cmd.wz},
                                 {cmd.vx * 0.25, cmd.vy * 0.25, cmd.wz},
                                 {cmd.vx, cmd.vy, 0.0},
                                 {cmd.vx * 0.5, cmd.vy * 0.5, 0.0},
                                 {0.0, 0.0, cmd.wz}};
  for (const BaseTwist& c : fallbacks) {
    if (!unsafe(c)) return tracker_.applyLimits(c, dt);
  }
  return tracker_.applyLimits({}, dt);
}

NavUpdate Navigator::update(const sim::Pose2& odometry, std::span<const sim::LaserScan> scans,
                            double time_s) {
  const double dt = last_time_s_ < 0.0 ? 0.0 : std::max(0.0, time_s - last_time_s_);
  last_time_s_ = time_s;
  // New scans only (the caller may pass the same scans on several ticks).
  std::vector<sim::LaserScan> fresh;
  for (const auto& s : scans) {
    auto it = last_scan_time_.find(s.frame);
    if (it != last_scan_time_.end() && s.time_s <= it->second) continue;
    last_scan_time_[s.frame] = s.time_s;
    fresh.push_back(s);
  }
  // Localise, then update the costmap at the new estimate.
  {
    const sim::ProfileScope timed(sim::ProfileSection::kAmcl);
    amcl_.update(odometry, fresh);
  }
  const sim::Pose2 est = amcl_.estimate();
  if (!fresh.empty() && amcl_.initialized()) {
    const sim::ProfileScope timed(sim::ProfileSection::kCostmap);
    costmap_.updateFromScans(est, fresh);
  }

  NavUpdate out;
  out.status = status_;
  if (phase_ == Phase::kIdle || phase_ == Phase::kDone) {
    out.cmd_vel = tracker_.stop(dt);
    out.reason = reason_;
    return out;
  }
  if (!amcl_.initialized()) return finish(NavStatus::kFailed, "not_localised", dt);

  // Localisation health.
  const Eigen::Matrix3d cov = amcl_.covariance();
  const double std_xy = std::sqrt(std::max(0.0, cov(0, 0) + cov(1, 1)));
  if (std_xy > config_.lost_std_m || amcl_.fitQuality() < config_.lost_fit_quality) {
    if (lost_since_s_ < 0.0) lost_since_s_ = time_s;
    if (time_s - lost_since_s_ >= config_.lost_time_s) {
      return finish(NavStatus::kFailed, "localisation_lost", dt);
    }
  } else {
    lost_since_s_ = -1.0;
  }

  // Goal reached on the estimate (and stopped)?
  const double d_goal = std::hypot(goal_.x - est.x, goal_.y - est.y);
  const double yaw_err = std::abs(wrapAngle(goal_.yaw - est.yaw));
  const BaseTwist& last = tracker_.lastCommand();
  const bool within_tolerance =
      d_goal <= config_.xy_tolerance_m && yaw_err <= config_.yaw_tolerance_rad;
  if (within_tolerance && std::hypot(last.vx, last.vy) <= config_.tracker.settle_speed_mps &&
      std::abs(last.wz) <= 0.05) {
    return finish(NavStatus::kSucceeded, "", dt);
  }
  // Inside the tolerance the tracker keeps closing in until the base settles; if something keeps
  // it from getting closer, stop where it is after a while (it is within tolerance).
  if (!within_tolerance) {
    within_tolerance_since_s_ = -1.0;
  } else if (within_tolerance_since_s_ < 0.0) {
    within_tolerance_since_s_ = time_s;
  } else if (time_s - within_tolerance_since_s_ >= config_.settle_timeout_s) {
    out.status = NavStatus::kRunning;
    out.cmd_vel = tracker_.stop(dt);
    return out;
  }

  if (phase_ == Phase::kEscape) {
    // Back away along the clearance gradient (holonomic: no turn), within the rollout check,
    // then plan afresh from the roomier pose.
    if (time_s >= escape_until_s_) {
      phase_ = Phase::kPlan;
      progress_ref_m_ = 1e30;
    } else {
      const Eigen::Vector2d g = costmap_.distanceGradient(est.x, est.y);
      BaseTwist cmd;
      if (g.norm() > 1e-6) {
        const Eigen::Vector2d v = g.normalized() * config_.escape_speed_mps;
        const double c = std::cos(est.yaw), sn = std::sin(est.yaw);
        cmd = {c * v.x() + sn * v.y(), -sn * v.x() + c * v.y(), 0.0};
      }
      const BaseTwist prev = tracker_.lastCommand();
      out.status = NavStatus::kRunning;
      out.cmd_vel = safeCommand(tracker_.applyLimits(cmd, dt), est, dt, prev);
      return out;
    }
  }
  if (phase_ == Phase::kPlan) {
    if (plan(time_s)) {
      phase_ = Phase::kTrack;
      if (progress_ref_m_ > 1e29) {
        progress_ref_m_ = pathLength(global_path_);
        progress_time_s_ = time_s;
      }
    } else {
      // Distinguish "no path at all" (static map) from "blocked" (by what the lasers see).
      const std::string why = reason_;
      if (why == "start_out_of_map" || why == "goal_out_of_map") {
        return finish(NavStatus::kFailed, why, dt);
      }
      PlanResult s = astar_.plan(static_costmap_, est, goal_);
      if (!s.ok && s.reason != "goal_in_collision" && escapes_ < config_.max_escapes) {
        // No way from this very pose, e.g. no room to turn beside a bin after dodging an
        // obstacle: back away into room first, then plan again.
        logger()->debug("no path to ({:.2f}, {:.2f}) from here ({}): backing away first", goal_.x,
                        goal_.y, s.reason);
        return beginEscape(time_s, est, dt);
      }
      if (!s.ok)
        return finish(NavStatus::kFailed, s.reason == "goal_in_collision" ? s.reason : "no_path",
                      dt);
      phase_ = Phase::kBlocked;
      if (blocked_since_s_ < 0.0) blocked_since_s_ = time_s;
      reason_ = "blocked";
    }
  }
  if (phase_ == Phase::kBlocked) {
    stats_.time_blocked_s += dt;
    if (time_s - blocked_since_s_ >= config_.blocked_timeout_s) {
      failure_detail_ = "no path past the obstacles the lasers see";
      return finish(NavStatus::kFailed, "blocked", dt);
    }
    const bool replan_due = time_s - last_replan_s_ >= config_.replan_interval_s;
    if (replan_due && plan(time_s)) {
      phase_ = Phase::kTrack;
      blocked_since_s_ = -1.0;
      reason_.clear();
    } else {
      if (replan_due && time_s - blocked_since_s_ >= config_.forget_far_marks_after_s) {
        // Marks where no beam reaches (behind a KR500) outlive the obstacle that left them. Forget
        // the far ones right after a failed replan: before the next one, half a second later, the
        // lasers mark again whatever they still see.
        costmap_.clearObstaclesFartherThan(est.x, est.y, config_.escape_keep_radius_m);
      }
      out.status = NavStatus::kRunning;
      out.cmd_vel = tracker_.stop(dt);
      return out;
    }
  }

  // Track: deform the band against the latest costmap; replan if it broke.
  const auto t0 = std::chrono::steady_clock::now();
  bool band_ok = [&] {
    const sim::ProfileScope timed(sim::ProfileSection::kNavPlanning);
    return band_.update(costmap_, est);
  }();
  stats_.max_band_ms = std::max(
      stats_.max_band_ms,
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  if (!band_ok) {
    ++stats_.band_breaks;
    logger()->debug("band broken ({}), replanning", band_.brokenReason());
    if (!plan(time_s) || !band_.update(costmap_, est)) {
      phase_ = Phase::kBlocked;
      if (blocked_since_s_ < 0.0) blocked_since_s_ = time_s;
      reason_ = "blocked";
      out.status = NavStatus::kRunning;
      out.cmd_vel = tracker_.stop(dt);
      return out;
    }
  }
  // Progress watchdog: oscillating or creeping for a whole timeout counts as blocked.
  const double remaining = band_.length();
  if (remaining < progress_ref_m_ - config_.progress_epsilon_m) {
    progress_ref_m_ = remaining;
    progress_time_s_ = time_s;
  } else if (time_s - progress_time_s_ >= config_.no_progress_timeout_s && d_goal > 0.5 &&
             escapes_ < config_.max_escapes) {
    logger()->debug("no progress towards ({:.2f}, {:.2f}): backing away from the nearest obstacle",
                    goal_.x, goal_.y);
    return beginEscape(time_s, est, dt);
  } else if (time_s - progress_time_s_ >= config_.no_progress_timeout_s && d_goal > 0.5) {
    failure_detail_ = "no progress along the band";
    if (logger()->should_log(spdlog::level::debug)) {
      int marks = 0;
      std::string where;
      for (int iy = 0; iy < costmap_.height(); ++iy) {
        for (int ix = 0; ix < costmap_.width(); ++ix) {
          const Eigen::Vector2d c = costmap_.cellCenter(ix, iy);
          if (costmap_.obstacleMarked(ix, iy) && std::hypot(c.x() - est.x, c.y() - est.y) < 1.5) {
            if (++marks <= 20) where += fmt::format(" ({:.2f},{:.2f})", c.x(), c.y());
          }
        }
      }
      logger()->debug(
          "stuck: clearance {:.3f} m, safety stops {}, band breaks {}, plans {}, "
          "{} laser marks within 1.5 m:{}; band {} bubbles, length {:.2f}",
          costmap_.footprintClearance(est), stats_.safety_stops, stats_.band_breaks,
          stats_.global_plans, marks, where, band_.bubbles().size(), band_.length());
    }
    return finish(NavStatus::kFailed, "blocked", dt);
  }
  const double clearance = costmap_.footprintClearance(est);
  const BaseTwist prev = tracker_.lastCommand();
  TrackerOutput t = tracker_.compute(band_.path(), est, clearance, dt);
  out.status = NavStatus::kRunning;
  const int stops_before = stats_.safety_stops;
  out.cmd_vel = safeCommand(t.cmd, est, dt, prev);
  if (stats_.safety_stops > stops_before) {
    if (unsafe_since_s_ < 0.0) unsafe_since_s_ = time_s;
    if (time_s - unsafe_since_s_ >= config_.stuck_replan_s) {
      // The band's yaws do not fit from where the base actually is: replan from here.
      unsafe_since_s_ = -1.0;
      phase_ = Phase::kPlan;
    }
  } else {
    unsafe_since_s_ = -1.0;
  }
  return out;
}

}  // namespace evb::planning
