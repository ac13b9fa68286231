// Navigation in the real worlds (Simbody base, Embree lasers, AMCL on the ray-cast survey map):
// the robot drives the mission's legs between view points, candidate poses and place poses in
// case A (static) and case B (the scenario's obstacles crossing the aisles), as the mission does.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "planning/navigator.h"
#include "server/mission/simulated_trial.h"
#include "sim/sensors.h"
#include "sim/world.h"
#include "tests/bench/suites.h"

namespace evb::bench {
namespace {

struct WorldDrives {
  int goals = 0;
  int reached = 0;
  std::vector<double> time_vs_ideal;
  std::vector<double> localisation_error_m;  // |estimate - truth|, every 0.5 s while driving
};

// The legs of a mission: each class's side of the table to its bin and back, and across.
std::vector<std::string> missionRoute(bool quick) {
  std::vector<std::string> route = {
      "bottom_view_1", "place_cover_plate_a",  "bottom_view_3", "place_cover_plate_a",
      "bottom_9",      "place_battery_module", "top_view_1",    "place_cover_plate_b",
      "top_view_2",    "place_battery_module", "top_view_3",    "place_l_bracket",
      "top_9",         "place_l_bracket",      "top_1",         "place_cover_plate_b",
      "top_view_4",    "place_battery_module", "bottom_1",      "place_l_bracket"};
  if (quick) route.resize(6);
  return route;
}

WorldDrives driveRoute(const std::string& scenario, const Options& options) {
  mission::SimulatedTrialOptions trial_options;
  trial_options.scenario = scenario;
  trial_options.source_root = options.source_root;
  trial_options.seed = 7;
  mission::SimulatedTrial trial(trial_options);
  sim::World* world = &trial.world();
  mission::KmrRobot& robot = trial.robot();
  const planning::Navigator& navigator = robot.navigation().navigator();
  const double max_speed = navigator.config().robot.limits.max_linear_speed_mps;
  WorldDrives out;
  for (const std::string& id : missionRoute(options.quick)) {
    const auto goal = robot.namedBasePose(id);
    if (!goal) continue;
    const sim::Pose2 from = world->trueBasePose();
    robot.startNavigation(*goal);
    ++out.goals;
    const double t0 = world->time();
    double next_sample = t0;
    skills::Progress progress = robot.navigationProgress();
    while (progress.isRunning() && world->time() - t0 < 150.0) {
      trial.step(0.01);
      progress = robot.navigationProgress();
      if (world->time() >= next_sample) {
        const sim::Pose2 est = robot.estimatedBasePose(), truth = world->trueBasePose();
        out.localisation_error_m.push_back(std::hypot(est.x - truth.x, est.y - truth.y));
        next_sample += 0.5;
      }
    }
    if (progress.state != skills::Progress::State::kSucceeded) continue;
    ++out.reached;
    const double path = navigator.stats().global_plans > 0
                            ? std::max(0.05, planning::pathLength(navigator.globalPath()))
                            : std::hypot(goal->x - from.x, goal->y - from.y);
    out.time_vs_ideal.push_back((world->time() - t0) / (path / max_speed));
  }
  return out;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::lround(q * (v.size() - 1)))];
}

}  // namespace

void runNavWorldBench(const Options& options, std::vector<Figure>& figures) {
  for (const char* scenario : {"case_a", "case_b"}) {
    const std::string suffix = std::string("_") + scenario;
    const WorldDrives d = driveRoute(scenario, options);
    figures.push_back({"nav_world_success_rate" + suffix,
                       d.goals ? double(d.reached) / d.goals : 0.0, "", "1.0 (mission legs)"});
    figures.push_back(
        {"nav_world_time_vs_ideal" + suffix, quantile(d.time_vs_ideal, 0.5), "x", ""});
    figures.push_back(
        {"amcl_err_m_p95_world" + suffix, quantile(d.localisation_error_m, 0.95), "m", "<= 0.05"});
  }
}

}  // namespace evb::bench
