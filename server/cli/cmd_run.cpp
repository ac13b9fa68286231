// `evbsort run`: headless trials of a scenario, the robot alone or with the simulated person;
// prints the results table of the paper's form, writes the report JSON and records everything in
// the results store.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/cli/commands.h"
#include "server/cli/scenario_generator.h"
#include "server/cli/trial_pool.h"
#include "server/mission/mission_report.h"
#include "server/mission/run.h"
#include "server/store/results_store.h"
#include "sim/profile.h"

namespace evb::server {
namespace {

namespace fs = std::filesystem;

struct RunOptions {
  std::string scenario = "case_a";
  int trials = 1;
  std::uint64_t seed = 1;
  std::string operator_mode = "none";  // none | sim (a headless run has no person at a page)
  double operator_faults = 0.0;
  std::string report_path;
  std::string db_path = "evbsort.db";
  bool quiet = false;
  int jobs = 1;
  std::optional<int> groot2_port;
  std::string tree_file;          // a tree variant instead of the scenario's tree
  bool watch_tree = false;        // reload the tree when its file changes
  bool profile = false;           // print where each trial's wall time went
  std::string profile_json_path;  // and write it as JSON here (implies profile)
};

// The profile table: each section's exclusive wall time over the trials, its share of the run
// threads' wall time, and its timed calls. "other" is what no section covers.
std::string formatProfile(const sim::TrialProfile& trials, const sim::TrialProfile& main_thread) {
  std::string out = "profile (wall time of the run threads)\n";
  char line[128];
  std::snprintf(line, sizeof(line), "%-22s %10s %7s %12s %10s\n", "section", "wall (s)", "share",
                "calls", "ms/call");
  out += line;
  const double total = trials.total_s > 0.0 ? trials.total_s : 1.0;
  const auto row = [&](std::string_view name, double s, std::uint64_t calls) {
    std::snprintf(line, sizeof(line), "%-22.*s %10.3f %6.1f%% %12llu %10.3f\n",
                  static_cast<int>(name.size()), name.data(), s, 100.0 * s / total,
                  static_cast<unsigned long long>(calls), calls > 0 ? 1e3 * s / calls : 0.0);
    out += line;
  };
  for (int i = 0; i < static_cast<int>(sim::ProfileSection::kCount); ++i) {
    const auto section = static_cast<sim::ProfileSection>(i);
    if (section == sim::ProfileSection::kStore) continue;
    row(sim::toString(section), trials.seconds[i], trials.calls[i]);
  }
  row("other", trials.total_s - trials.sectionsSum(), 0);
  row("total", trials.total_s, 0);
  const int store = static_cast<int>(sim::ProfileSection::kStore);
  std::snprintf(line, sizeof(line), "store (main thread, beside the runs): %.3f s in %llu calls\n",
                main_thread.seconds[store],
                static_cast<unsigned long long>(main_thread.calls[store]));
  out += line;
  return out;
}

nlohmann::json profileJson(const sim::TrialProfile& profile) {
  nlohmann::json sections = nlohmann::json::object();
  for (int i = 0; i < static_cast<int>(sim::ProfileSection::kCount); ++i) {
    sections[std::string(sim::toString(static_cast<sim::ProfileSection>(i)))] = {
        {"wall_s", profile.seconds[i]}, {"calls", profile.calls[i]}};
  }
  return {{"total_wall_s", profile.total_s},
          {"other_wall_s", profile.total_s - profile.sectionsSum()},
          {"sections", sections}};
}

int runTrials(const RunOptions& options, const GlobalOptions& globals) {
  if (options.trials < 1) throw std::invalid_argument("--trials must be at least 1");
  if (options.jobs < 1) throw std::invalid_argument("--jobs must be at least 1");
  if (options.groot2_port && options.jobs > 1) {
    throw std::invalid_argument("--groot2-port watches one trial at a time: use it with --jobs 1");
  }
  if (options.operator_faults < 0.0 || options.operator_faults > 1.0) {
    throw std::invalid_argument("--operator-faults must be a probability in [0, 1]");
  }
  const std::optional<OperatorMode> operator_mode =
      mission::parseOperatorMode(options.operator_mode);
  if (!operator_mode ||
      (*operator_mode != OperatorMode::kNone && *operator_mode != OperatorMode::kSim)) {
    throw std::invalid_argument("--operator must be none or sim for a headless run, not '" +
                                options.operator_mode +
                                "' (web and assist need a person: use evbsort serve)");
  }
  const bool profile = options.profile || !options.profile_json_path.empty();
  sim::TrialProfile main_profile;
  const sim::ProfileRecording main_recording(profile ? &main_profile : nullptr);
  std::vector<sim::TrialProfile> profiles(static_cast<std::size_t>(options.trials));
  // gen:S, a generated layout, is written to a file for the trials to load; stored as "gen:S".
  const std::string scenario = scenarioFileFor(options.scenario, globals.source_root);
  ResultsStore store(options.db_path);
  RunRecord record;
  record.scenario = options.scenario;
  for (int i = 0; i < options.trials; ++i) record.seeds.push_back(options.seed + i);
  record.operator_mode = std::string(mission::toString(*operator_mode));
  record.operator_fault_probability = options.operator_faults;
  record.source = "run";
  if (!options.tree_file.empty()) {
    if (!fs::is_regular_file(options.tree_file)) {
      throw std::invalid_argument("--tree " + options.tree_file + ": no such file");
    }
    record.tree = options.tree_file;
  }
  // Up to --jobs trials at once, each a Run on its own thread (the pool of `evbsort campaign`):
  // a trial depends only on its scenario and seed, so the report is the same whatever runs
  // beside it (wall times aside).
  const std::string tree_file =
      options.tree_file.empty() ? "" : fs::absolute(options.tree_file).lexically_normal().string();
  PoolRun run;
  run.store = &store;
  run.record = record;
  for (int index = 0; index < options.trials; ++index) {
    RunConfig config;
    config.scenario = scenario;
    config.seed = options.seed + static_cast<std::uint64_t>(index);
    config.operator_mode = *operator_mode;
    config.operator_fault_probability = options.operator_faults;
    config.source_root = globals.source_root;
    config.tree_file = tree_file;
    // Every trial publishes on the same port (one trial at a time, --jobs 1): the previous
    // trial's Run, and its sockets, are gone.
    config.groot2_port = options.groot2_port;
    config.profile = profile;
    config.watch_tree = options.watch_tree;
    run.trials.push_back(config);
  }
  std::vector<PoolRun> runs = {std::move(run)};
  PoolOptions pool;
  pool.jobs = options.jobs;
  pool.quiet = options.quiet;
  pool.on_trial_ended = [&profiles](std::size_t, int index, const Run& trial) {
    profiles[static_cast<std::size_t>(index)] = trial.profile();
  };
  const PoolRunOutcome outcome = std::move(runTrialPool(runs, pool).front());
  const std::string& run_id = outcome.run_id;
  const MissionReport& report = outcome.report;
  const std::string& report_json = outcome.report_json;
  const std::string& final_status = outcome.status;
  std::cout << formatResultsTable(report) << std::flush;
  std::cout << "results stored as run " << run_id << " in " << options.db_path << '\n';
  if (!options.report_path.empty()) {
    std::ofstream out(options.report_path);
    if (!out) throw std::runtime_error("cannot write the report to " + options.report_path);
    out << report_json << '\n';
    std::cout << "report written to " << options.report_path << '\n';
  }
  if (profile) {
    sim::TrialProfile all;
    nlohmann::json per_trial = nlohmann::json::array();
    for (std::size_t i = 0; i < profiles.size(); ++i) {
      all += profiles[i];
      per_trial.push_back(profileJson(profiles[i]));
      per_trial.back()["seed"] = options.seed + i;
    }
    std::cout << formatProfile(all, main_profile);
    if (!options.profile_json_path.empty()) {
      nlohmann::json json = profileJson(all);
      json["trials"] = per_trial;
      const int store_index = static_cast<int>(sim::ProfileSection::kStore);
      json["store_main_thread_wall_s"] = main_profile.seconds[store_index];
      std::ofstream out(options.profile_json_path);
      if (!out)
        throw std::runtime_error("cannot write the profile to " + options.profile_json_path);
      out << json.dump(2) << '\n';
      std::cout << "profile written to " << options.profile_json_path << '\n';
    }
  }
  return final_status == "finished" ? 0 : 1;
}

}  // namespace

void addRunCommand(CLI::App& app, const GlobalOptions& globals, Action& action) {
  auto options = std::make_shared<RunOptions>();
  CLI::App* command = app.add_subcommand(
      "run", "Run headless trials, the robot alone or with the simulated person");
  command
      ->add_option(
          "--scenario", options->scenario,
          "case_a, case_b, mini, a scenario path, or gen:S (the generated layout of seed S)")
      ->capture_default_str();
  command->add_option("--trials", options->trials, "Number of trials (seeds S, S+1, ...)")
      ->capture_default_str();
  command->add_option("--seed", options->seed, "Seed of the first trial")->capture_default_str();
  command
      ->add_option("--operator", options->operator_mode,
                   "none: the robot initialises its tracker itself; sim: and asks the simulated "
                   "person when it cannot")
      ->capture_default_str();
  command
      ->add_option("--operator-faults", options->operator_faults,
                   "Probability that the simulated operator answers wrongly")
      ->capture_default_str();
  command->add_option("--report", options->report_path, "Write the report JSON to this file");
  command->add_option("--db", options->db_path, "Results store (SQLite)")->capture_default_str();
  command->add_flag("--quiet", options->quiet, "No progress line");
  command->add_option("--tree", options->tree_file,
                      "Run this BT XML instead of the scenario's tree (a tree variant)");
  command->add_flag("--watch-tree", options->watch_tree,
                    "Reload the tree (--tree, or the scenario's) when its file changes: it takes "
                    "over at the next part placed or given up; a broken edit is reported and "
                    "ignored");
  command
      ->add_option("--jobs", options->jobs,
                   "Trials run at once, each on its own thread (the report is the same)")
      ->capture_default_str();
  command
      ->add_option("--groot2-port", options->groot2_port,
                   "Serve Groot2 live monitoring on this port and the next (off by default)")
      ->check(CLI::Range(1, 65534));
  command->add_flag("--profile", options->profile,
                    "Print where each trial's wall time goes (physics, sensors, planning, ...)");
  command->add_option("--profile-json", options->profile_json_path,
                      "Also write that profile as JSON to this file (per trial and in all)");
  command->callback([&globals, &action, options] {
    action = [&globals, options] { return runTrials(*options, globals); };
  });
}

}  // namespace evb::server
