// Navigation figures: A* time, elastic-band update time, AMCL update time and accuracy on case A
// routes, case-B-style success with obstacles dropped on the path, time to goal versus ideal.
// The map and lasers are the 2D replica of case A in tests/planning/nav_sim.* (analytic ray
// casting of the scenario's footprints), until the Simbody World drives these runs.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>

#include "planning/astar.h"
#include "planning/elastic_band.h"
#include "planning/navigator.h"
#include "tests/bench/suites.h"
#include "tests/planning/nav_sim.h"

namespace evb::bench {
namespace {

using planning::testing::DriveOptions;
using planning::testing::DriveResult;
// Thread CPU time: the machine is shared by parallel builds, which would inflate wall time.
struct Clock {
  static double now() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
  }
};

double ms(double a, double b) { return b - a; }

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double idx = p * (v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(idx));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (idx - lo) * (v[hi] - v[lo]);
}

// Random base poses where the footprint fits, away from the walls (seeded).
std::vector<sim::Pose2> randomFreePoses(const planning::Costmap& cm, int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(-4.0, 4.0), uy(-3.0, 3.0), ua(-M_PI, M_PI);
  std::vector<sim::Pose2> out;
  while (static_cast<int>(out.size()) < n) {
    const sim::Pose2 p{ux(rng), uy(rng), ua(rng)};
    if (!cm.footprintCollides(p)) out.push_back(p);
  }
  return out;
}

}  // namespace

void runNavBench(const Options& options, std::vector<Figure>& figures) {
  const auto map =
      std::make_shared<const planning::OccupancyMap>(planning::testing::workstationGrid());
  planning::NavigatorConfig config;
  config.robot = planning::navRobotParams(
      sim::RobotModel::load((options.source_root.empty() ? std::string(".") : options.source_root) +
                            "/assets/robot/kmr_iiwa.json"));
  const planning::testing::WorkstationPoses poses;

  // astar_ms: median over 100 start/goal pairs (named poses and random free poses).
  {
    planning::CostmapConfig cc;
    cc.footprint = config.robot.footprint;
    planning::Costmap cm(map, cc);
    planning::AStar astar;
    std::vector<sim::Pose2> named = poses.all();
    named.push_back(poses.start);
    std::vector<sim::Pose2> rnd = randomFreePoses(cm, 200, 17);
    std::vector<double> times;
    int ok = 0;
    const int pairs = options.quick ? 20 : 100;
    for (int i = 0; i < pairs; ++i) {
      const sim::Pose2 a = i % 2 ? named[i % named.size()] : rnd[2 * i];
      const sim::Pose2 b = i % 3 ? named[(i * 7 + 3) % named.size()] : rnd[2 * i + 1];
      const auto t0 = Clock::now();
      planning::PlanResult r = astar.plan(cm, a, b);
      times.push_back(ms(t0, Clock::now()));
      ok += r.ok;
    }
    figures.push_back({"astar_ms", percentile(times, 0.5), "ms", "<= 20"});
    figures.push_back({"astar_success_rate", static_cast<double>(ok) / pairs, "", ""});
  }

  // eband_update_ms: median band update while the robot moves along a planned path past an
  // obstacle marked in the costmap half way.
  {
    planning::CostmapConfig cc;
    cc.footprint = config.robot.footprint;
    planning::Costmap cm(map, cc);
    planning::AStar astar;
    planning::ElasticBand band;
    std::vector<double> times;
    int updates = 0, broken = 0;
    for (const auto& goal : {poses.view_bottom, poses.view_top, poses.place_l_bracket}) {
      cm.clearObstacleLayer();
      planning::PlanResult r = astar.plan(cm, poses.start, goal);
      if (!r.ok) continue;
      const sim::Pose2 mid = r.path[r.path.size() / 2];
      for (double a = 0; a < 2 * M_PI; a += 0.1) {
        cm.markObstacle(mid.x + 0.6 * std::cos(mid.yaw + M_PI / 2) + 0.15 * std::cos(a),
                        mid.y + 0.6 * std::sin(mid.yaw + M_PI / 2) + 0.15 * std::sin(a));
      }
      cm.refresh();
      band.setPath(r.path, cm);
      for (std::size_t i = 0; i < r.path.size(); i += 4) {
        const auto t0 = Clock::now();
        broken += !band.update(cm, r.path[i]);
        ++updates;
        times.push_back(ms(t0, Clock::now()));
      }
    }
    figures.push_back({"eband_update_ms", percentile(times, 0.5), "ms", "<= 2"});
    figures.push_back({"eband_broken_fraction", updates ? double(broken) / updates : 0.0, "", ""});
  }

  // Closed-loop drives on case A routes (the mission's legs), then case-B-style drives.
  std::vector<double> amcl_ms, loc_err, time_ratio;
  auto collect = [&](planning::Navigator& nav, const DriveResult& r) {
    (void)nav;
    loc_err.insert(loc_err.end(), r.loc_errors_m.begin(), r.loc_errors_m.end());
    if (r.status == planning::NavStatus::kSucceeded && r.initial_path_m > 0.1) {
      time_ratio.push_back(r.time_s /
                           (r.initial_path_m / config.robot.limits.max_linear_speed_mps));
    }
  };
  {
    const std::vector<sim::Pose2> route = {poses.view_bottom,        poses.place_cover_plate_a,
                                           poses.grasp_bottom_right, poses.place_battery_module,
                                           poses.view_top,           poses.place_cover_plate_b,
                                           poses.grasp_top_left,     poses.place_l_bracket,
                                           poses.view_bottom};
    planning::Navigator nav(map, config);
    planning::testing::Scene2 scene = planning::testing::workstationScene();
    sim::Pose2 at = poses.start;
    planning::testing::KinematicBase base(poses.start, config.robot.limits, 1);
    DriveOptions o;
    o.seed = 1;
    o.base = &base;
    o.on_tick = [&](double, const sim::Pose2&, planning::testing::Scene2&) {
      if (nav.amcl().updates() > 0) amcl_ms.push_back(nav.amcl().lastUpdateMs());
    };
    const std::size_t legs = options.quick ? 3 : route.size();
    for (std::size_t i = 0; i < legs; ++i) {
      // Each leg continues from where the last one ended (the Navigator keeps its AMCL).
      DriveResult r = planning::testing::drive(nav, scene, at, route[i], o);
      collect(nav, r);
      at = r.true_pose;
      o.start_time_s = r.end_time_s + 1.0;
      ++o.seed;
    }
  }
  std::sort(amcl_ms.begin(), amcl_ms.end());
  amcl_ms.erase(std::unique(amcl_ms.begin(), amcl_ms.end()), amcl_ms.end());
  figures.push_back(
      {"amcl_update_ms", percentile(amcl_ms, 0.5), "ms", "<= 5 (at most 1,000 particles)"});
  figures.push_back({"amcl_err_m_p95", percentile(loc_err, 0.95), "m", "<= 0.05"});

  {
    const int goals = options.quick ? 10 : 50;
    const std::vector<sim::Pose2> targets = poses.all();
    planning::Navigator nav(map, config);
    planning::testing::Scene2 base_scene = planning::testing::workstationScene();
    std::mt19937_64 rng(2024);
    std::uniform_real_distribution<double> ahead(1.5, 3.0), lateral(-0.1, 0.1), coin(0.0, 1.0);
    sim::Pose2 at = poses.start;
    planning::testing::KinematicBase base(poses.start, config.robot.limits, 2);
    double now = 0.0;
    int success = 0, with_obstacle = 0;
    const char* trace_env = std::getenv("EVB_NAV_BENCH_TRACE");
    const int trace = trace_env ? std::atoi(trace_env) : -1;
    for (int g = 0; g < goals; ++g) {
      const sim::Pose2 goal = targets[(g * 5 + 1) % targets.size()];
      if (std::hypot(goal.x - at.x, goal.y - at.y) < 0.2) continue;
      planning::testing::Scene2 scene = base_scene;
      DriveOptions o;
      o.seed = 100 + g;
      o.max_time_s = 150.0;
      o.base = &base;
      o.start_time_s = now;
      bool spawned = false;
      const double spawn_ahead = ahead(rng), spawn_lateral = lateral(rng);
      const bool box = coin(rng) < 0.5;
      o.on_tick = [&](double t, const sim::Pose2& truth, planning::testing::Scene2& s) {
        if (nav.amcl().updates() > 0) amcl_ms.push_back(nav.amcl().lastUpdateMs());
        if (trace == g) {
          const sim::Pose2 e = nav.estimate();
          std::fprintf(stderr,
                       "  t=%.2f true (%.2f %.2f %.2f) est (%.2f %.2f %.2f) reason '%s' "
                       "plans %d breaks %d stops %d path %zu\n",
                       t, truth.x, truth.y, truth.yaw, e.x, e.y, e.yaw, nav.reason().c_str(),
                       nav.stats().global_plans, nav.stats().band_breaks, nav.stats().safety_stops,
                       nav.globalPath().size());
        }
        if (spawned || nav.globalPath().size() < 2) return;
        spawned = true;
        // The case-B policy: a human-sized primitive on the planned path, ahead of the robot.
        const auto& path = nav.globalPath();
        double s_acc = 0.0;
        for (std::size_t i = 1; i < path.size(); ++i) {
          s_acc += std::hypot(path[i].x - path[i - 1].x, path[i].y - path[i - 1].y);
          if (s_acc < spawn_ahead) continue;
          if (std::hypot(path[i].x - goal.x, path[i].y - goal.y) < 1.0) return;
          if (std::hypot(path[i].x - truth.x, path[i].y - truth.y) < 1.2) return;
          const double nx = -std::sin(path[i].yaw), ny = std::cos(path[i].yaw);
          const double cx = path[i].x + spawn_lateral * nx, cy = path[i].y + spawn_lateral * ny;
          if (box) {
            s.boxes.push_back({cx, cy, 0.25, 0.25});
          } else {
            s.circles.push_back({cx, cy, 0.25});
          }
          if (trace == g) std::fprintf(stderr, "  obstacle at (%.2f %.2f) box %d\n", cx, cy, box);
          return;
        }
      };
      DriveResult r = planning::testing::drive(nav, scene, at, goal, o);
      success += r.status == planning::NavStatus::kSucceeded && !r.collided;
      with_obstacle += !scene.boxes.empty() && scene.boxes.size() > base_scene.boxes.size();
      with_obstacle += scene.circles.size() > base_scene.circles.size();
      if (std::getenv("EVB_NAV_BENCH_VERBOSE")) {
        std::fprintf(stderr, "case_b goal %d (%.2f %.2f %.2f): status %d %s collided %d t %.1f s\n",
                     g, goal.x, goal.y, goal.yaw, static_cast<int>(r.status), r.reason.c_str(),
                     r.collided, r.time_s);
      }
      collect(nav, r);
      at = r.true_pose;
      now = r.end_time_s + 1.0;
    }
    figures.push_back(
        {"nav_success_rate_case_b", static_cast<double>(success) / goals, "", "1.0 over 50 goals"});
    // Drives too short for the policy's 1.5-3 m look-ahead (or ending within 1 m) get none.
    figures.push_back(
        {"nav_case_b_drives_with_obstacle", static_cast<double>(with_obstacle), "", ""});
  }
  figures.push_back({"nav_time_vs_ideal", percentile(time_ratio, 0.5), "x",
                     "median time / (path length / 0.9 m/s)"});
}

}  // namespace evb::bench
