// `evbsort run`: headless trials of a scenario with the simulated operator; prints the results
// table of the paper's form, writes the report JSON and records everything in the results store.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "server/api/trial_recorder.h"
#include "server/cli/commands.h"
#include "server/mission/mission_report.h"
#include "server/mission/run.h"
#include "server/store/results_store.h"

namespace evb::server {
namespace {

struct RunOptions {
  std::string scenario = "case_a";
  int trials = 1;
  std::uint64_t seed = 1;
  double operator_faults = 0.0;
  std::string report_path;
  std::string db_path = "evbsort.db";
  bool quiet = false;
  int jobs = 1;
  std::optional<int> groot2_port;
};

// Collects a run's events on its thread; the main thread drains them into the store.
class EventBuffer {
 public:
  void push(const RunEvent& event) {
    std::lock_guard lock(mutex_);
    events_.push_back(event);
  }
  std::vector<RunEvent> drain() {
    std::lock_guard lock(mutex_);
    std::vector<RunEvent> out;
    out.swap(events_);
    return out;
  }

 private:
  std::mutex mutex_;
  std::vector<RunEvent> events_;
};

void flushEvents(ResultsStore& store, const std::string& run_id, int trial, EventBuffer& buffer,
                 std::uint64_t& sequence) {
  std::vector<StoredEvent> stored;
  for (const RunEvent& event : buffer.drain()) {
    stored.push_back({++sequence, trial, event.sim_time_s, event.type, event.json});
  }
  if (!stored.empty()) store.appendEvents(run_id, stored);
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
  ResultsStore store(options.db_path);
  RunRecord record;
  record.scenario = options.scenario;
  for (int i = 0; i < options.trials; ++i) record.seeds.push_back(options.seed + i);
  record.operator_mode = "auto";
  record.operator_fault_probability = options.operator_faults;
  record.source = "run";
  const std::string run_id = store.beginRun(record);
  const bool terminal = isatty(STDERR_FILENO) != 0 && !options.quiet;

  MissionReport report;
  report.scenario = options.scenario;
  std::uint64_t event_sequence = 0;
  std::string final_status = "finished";
  std::string failure;

  // Up to --jobs trials at once, each a Run on its own thread: a trial depends only on its
  // scenario and seed, so the report is the same whatever runs beside it (wall times aside).
  struct ActiveTrial {
    int index = 0;  // from 0; the trial's number is index + 1
    std::unique_ptr<Run> run;
    std::unique_ptr<EventBuffer> buffer;
    int listener = -1;
    std::unique_ptr<TrialRecorder> recorder;
  };
  std::vector<std::optional<TrialResult>> results(static_cast<std::size_t>(options.trials));
  std::vector<ActiveTrial> active;
  int next = 0;
  int done_count = 0;
  int placed_so_far = 0;
  const auto started = std::chrono::steady_clock::now();
  auto startTrial = [&](int index) {
    RunConfig config;
    config.scenario = options.scenario;
    config.seed = options.seed + static_cast<std::uint64_t>(index);
    config.operator_mode = OperatorMode::kAuto;
    config.operator_fault_probability = options.operator_faults;
    config.source_root = globals.source_root;
    // Every trial publishes on the same port (one trial at a time, --jobs 1): the previous
    // trial's Run, and its sockets, are gone.
    config.groot2_port = options.groot2_port;
    ActiveTrial trial;
    trial.index = index;
    try {
      trial.run = std::make_unique<Run>(run_id + "." + std::to_string(index + 1), config);
    } catch (...) {
      store.finishRun(run_id, "failed", "", "could not create the run");
      throw;
    }
    if (index == 0) {
      // Once the port is bound, so the line is true when it shows.
      if (options.groot2_port) {
        std::cout << "Groot2: connect to 127.0.0.1:" << *options.groot2_port << std::endl;
      }
      report.class_order = trial.run->classOrder();
    }
    trial.buffer = std::make_unique<EventBuffer>();
    EventBuffer* buffer = trial.buffer.get();
    trial.listener = trial.run->addEventListener([buffer](const RunEvent& e) { buffer->push(e); });
    trial.recorder = std::make_unique<TrialRecorder>(store, run_id, index + 1);
    trial.run->start();
    std::fprintf(stderr, "%strial %d/%d (seed %llu) started\n", terminal ? "\r\033[K" : "",
                 index + 1, options.trials, static_cast<unsigned long long>(config.seed));
    active.push_back(std::move(trial));
  };
  auto finishTrial = [&](ActiveTrial& trial) {
    trial.run->wait();
    trial.run->removeEventListener(trial.listener);
    flushEvents(store, run_id, trial.index + 1, *trial.buffer, event_sequence);
    const auto snapshot = trial.run->snapshot();
    TrialResult result = trial.run->trialResult();
    MissionReport one = report;
    one.trials = {result};
    trial.recorder->finish(nlohmann::json::parse(toJson(one))["trials"][0].dump());
    int placed = 0;
    for (const auto& [name, cls] : result.classes) placed += cls.placed;
    placed_so_far += placed;
    std::fprintf(stderr, "%strial %d: %d/%zu parts placed, sim %.1f min, wall %.1f s%s%s\n",
                 terminal ? "\r\033[K" : "", trial.index + 1, placed, result.parts.size(),
                 result.sim_time_s / 60.0, result.wall_time_s,
                 snapshot && snapshot->failure ? ", failed: " : "",
                 snapshot && snapshot->failure ? snapshot->failure->c_str() : "");
    if (snapshot && snapshot->status == RunStatus::kFailed && final_status != "failed") {
      final_status = "failed";
      failure = snapshot->failure.value_or("");
    }
    results[static_cast<std::size_t>(trial.index)] = std::move(result);
    ++done_count;
  };

  while (next < options.trials || !active.empty()) {
    while (static_cast<int>(active.size()) < options.jobs && next < options.trials) {
      startTrial(next++);
    }
    std::string progress;
    for (auto trial = active.begin(); trial != active.end();) {
      auto snapshot = trial->run->snapshot();
      const bool done = snapshot && (snapshot->status == RunStatus::kFinished ||
                                     snapshot->status == RunStatus::kStopped ||
                                     snapshot->status == RunStatus::kFailed);
      flushEvents(store, run_id, trial->index + 1, *trial->buffer, event_sequence);
      if (snapshot) {
        trial->recorder->observe(*snapshot);
        char line[96];
        std::snprintf(line, sizeof(line), "  #%d %d/%d %.0fs", trial->index + 1,
                      snapshot->parts_placed, snapshot->parts_total, snapshot->sim_time_s);
        progress += line;
      }
      if (done) {
        finishTrial(*trial);
        trial = active.erase(trial);
      } else {
        ++trial;
      }
    }
    if (terminal && !active.empty()) {
      const double wall_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      const double eta_s =
          done_count > 0 ? wall_s / done_count * (options.trials - done_count) : 0.0;
      std::fprintf(stderr, "\r\033[K%d/%d trials done, %d parts placed, ETA %s%s", done_count,
                   options.trials, placed_so_far,
                   done_count > 0 ? (std::to_string(static_cast<int>(eta_s)) + " s").c_str() : "-",
                   progress.c_str());
    }
    if (!active.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  if (terminal) std::fprintf(stderr, "\r\033[K");
  for (std::optional<TrialResult>& result : results) report.trials.push_back(std::move(*result));
  const std::string report_json = toJson(report);
  store.finishRun(run_id, final_status, report_json, failure);
  std::cout << formatResultsTable(report) << std::flush;
  std::cout << "results stored as run " << run_id << " in " << options.db_path << '\n';
  if (!options.report_path.empty()) {
    std::ofstream out(options.report_path);
    if (!out) throw std::runtime_error("cannot write the report to " + options.report_path);
    out << report_json << '\n';
    std::cout << "report written to " << options.report_path << '\n';
  }
  return final_status == "finished" ? 0 : 1;
}

}  // namespace

void addRunCommand(CLI::App& app, const GlobalOptions& globals, Action& action) {
  auto options = std::make_shared<RunOptions>();
  CLI::App* command =
      app.add_subcommand("run", "Run headless trials with the simulated operator; print results");
  command->add_option("--scenario", options->scenario, "case_a, case_b, mini, or a scenario path")
      ->capture_default_str();
  command->add_option("--trials", options->trials, "Number of trials (seeds S, S+1, ...)")
      ->capture_default_str();
  command->add_option("--seed", options->seed, "Seed of the first trial")->capture_default_str();
  command
      ->add_option("--operator-faults", options->operator_faults,
                   "Probability that the simulated operator answers wrongly")
      ->capture_default_str();
  command->add_option("--report", options->report_path, "Write the report JSON to this file");
  command->add_option("--db", options->db_path, "Results store (SQLite)")->capture_default_str();
  command->add_flag("--quiet", options->quiet, "No progress line");
  command
      ->add_option("--jobs", options->jobs,
                   "Trials run at once, each on its own thread (the report is the same)")
      ->capture_default_str();
  command
      ->add_option("--groot2-port", options->groot2_port,
                   "Serve Groot2 live monitoring on this port and the next (off by default)")
      ->check(CLI::Range(1, 65534));
  command->callback([&globals, &action, options] {
    action = [&globals, options] { return runTrials(*options, globals); };
  });
}

}  // namespace evb::server
