// The trial pool (trial_pool.h): Runs on their own threads, their events and results written to
// the stores from this (the calling) thread only, a progress line on a terminal.
#include "server/cli/trial_pool.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <thread>

#include "server/api/trial_recorder.h"
#include "sim/profile.h"

namespace evb::server {
namespace {

// Collects a run's events on its thread; the pool's thread drains them into the store.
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

// A PoolRun as it goes: its id in the store and what its trials gave so far.
struct RunState {
  std::string run_id;
  PoolRunOutcome outcome;
  std::vector<std::optional<TrialResult>> results;
  std::uint64_t event_sequence = 0;  // one sequence over the run's trials, as the store wants
  int ended = 0;
  bool class_order_known = false;
};

struct ActiveTrial {
  std::size_t run = 0;  // index into the runs
  int index = 0;        // from 0; the trial's number in its run is index + 1
  int number = 0;       // from 1, over all the pool's trials, for progress lines
  // Declared before the Run, so that it outlives the Run's thread (which pushes into it) when an
  // exception unwinds the pool.
  std::unique_ptr<EventBuffer> buffer;
  std::unique_ptr<Run> handle;
  int listener = -1;
  std::unique_ptr<TrialRecorder> recorder;
};

void flushEvents(ResultsStore& store, RunState& state, int trial, EventBuffer& buffer) {
  const sim::ProfileScope timed(sim::ProfileSection::kStore);
  std::vector<StoredEvent> stored;
  for (const RunEvent& event : buffer.drain()) {
    stored.push_back({++state.event_sequence, trial, event.sim_time_s, event.type, event.json});
  }
  if (!stored.empty()) store.appendEvents(state.run_id, stored);
}

}  // namespace

std::vector<PoolRunOutcome> runTrialPool(std::vector<PoolRun>& runs, const PoolOptions& options) {
  if (options.jobs < 1) throw std::invalid_argument("--jobs must be at least 1");
  int total = 0;
  std::vector<RunState> states(runs.size());
  for (std::size_t r = 0; r < runs.size(); ++r) {
    PoolRun& run = runs[r];
    if (run.store == nullptr) throw std::invalid_argument("a pool run has no store");
    run.record.seeds.clear();
    for (const RunConfig& config : run.trials) run.record.seeds.push_back(config.seed);
    states[r].run_id = run.store->beginRun(run.record);
    states[r].outcome.run_id = states[r].run_id;
    states[r].outcome.report.scenario = run.record.scenario;
    states[r].outcome.report.operator_mode = run.record.operator_mode;
    states[r].results.resize(run.trials.size());
    total += static_cast<int>(run.trials.size());
  }
  const bool terminal = isatty(STDERR_FILENO) != 0 && !options.quiet;
  const char* clear = terminal ? "\r\033[K" : "";

  std::vector<ActiveTrial> active;
  std::size_t next_run = 0;
  int next_index = 0;
  int started_count = 0;
  int done_count = 0;
  int placed_so_far = 0;
  bool groot2_announced = false;
  const auto started = std::chrono::steady_clock::now();

  auto finishRunIfEnded = [&](std::size_t r) {
    RunState& state = states[r];
    if (state.ended != static_cast<int>(runs[r].trials.size())) return;
    for (std::optional<TrialResult>& result : state.results) {
      state.outcome.report.trials.push_back(std::move(*result));
    }
    state.outcome.report_json = toJson(state.outcome.report);
    const sim::ProfileScope timed(sim::ProfileSection::kStore);
    runs[r].store->finishRun(state.run_id, state.outcome.status, state.outcome.report_json,
                             state.outcome.failure);
  };
  auto startTrial = [&](std::size_t r, int index) {
    PoolRun& run = runs[r];
    RunState& state = states[r];
    RunConfig config = run.trials[static_cast<std::size_t>(index)];
    // Trials side by side each render on one thread: the cores go to the trials (the frames,
    // and so the report, are the same).
    if (options.jobs > 1 && config.render_threads == 0) config.render_threads = 1;
    ActiveTrial trial;
    trial.run = r;
    trial.index = index;
    trial.number = ++started_count;
    try {
      trial.handle = std::make_unique<Run>(state.run_id + "." + std::to_string(index + 1), config);
    } catch (const std::exception& error) {
      run.store->finishRun(state.run_id, "failed", "",
                           std::string("could not create the run: ") + error.what());
      throw;
    }
    if (config.groot2_port && !groot2_announced) {
      // Once the port is bound, so the line is true when it shows.
      std::printf("Groot2: connect to 127.0.0.1:%d\n", *config.groot2_port);
      std::fflush(stdout);
      groot2_announced = true;
    }
    if (!state.class_order_known) {
      state.outcome.report.class_order = trial.handle->classOrder();
      state.class_order_known = true;
    }
    trial.buffer = std::make_unique<EventBuffer>();
    EventBuffer* buffer = trial.buffer.get();
    trial.listener =
        trial.handle->addEventListener([buffer](const RunEvent& e) { buffer->push(e); });
    trial.recorder = std::make_unique<TrialRecorder>(*run.store, state.run_id, index + 1);
    trial.handle->start();
    std::fprintf(stderr, "%strial %d/%d (%s%sseed %llu) started\n", clear, trial.number, total,
                 run.label.c_str(), run.label.empty() ? "" : ", ",
                 static_cast<unsigned long long>(config.seed));
    active.push_back(std::move(trial));
  };
  auto finishTrial = [&](ActiveTrial& trial) {
    PoolRun& run = runs[trial.run];
    RunState& state = states[trial.run];
    trial.handle->wait();
    trial.handle->removeEventListener(trial.listener);
    flushEvents(*run.store, state, trial.index + 1, *trial.buffer);
    const auto snapshot = trial.handle->snapshot();
    TrialResult result = trial.handle->trialResult();
    if (options.on_trial_ended) options.on_trial_ended(trial.run, trial.index, *trial.handle);
    MissionReport one = state.outcome.report;
    one.trials = {result};
    {
      const sim::ProfileScope timed(sim::ProfileSection::kStore);
      trial.recorder->finish(nlohmann::json::parse(toJson(one))["trials"][0].dump());
    }
    int placed = 0;
    for (const auto& [name, cls] : result.classes) placed += cls.placed;
    placed_so_far += placed;
    std::fprintf(stderr, "%strial %d: %d/%zu parts placed, sim %.1f min, wall %.1f s%s%s\n", clear,
                 trial.number, placed, result.parts.size(), result.sim_time_s / 60.0,
                 result.wall_time_s, snapshot && snapshot->failure ? ", failed: " : "",
                 snapshot && snapshot->failure ? snapshot->failure->c_str() : "");
    if (snapshot && snapshot->status == RunStatus::kFailed && state.outcome.status != "failed") {
      state.outcome.status = "failed";
      state.outcome.failure = snapshot->failure.value_or("");
    }
    state.results[static_cast<std::size_t>(trial.index)] = std::move(result);
    ++state.ended;
    ++done_count;
    finishRunIfEnded(trial.run);
  };
  // Runs without trials end at once.
  for (std::size_t r = 0; r < runs.size(); ++r) finishRunIfEnded(r);

  auto moreToStart = [&] {
    while (next_run < runs.size() && next_index >= static_cast<int>(runs[next_run].trials.size())) {
      ++next_run;
      next_index = 0;
    }
    return next_run < runs.size();
  };
  while (moreToStart() || !active.empty()) {
    while (static_cast<int>(active.size()) < options.jobs && moreToStart()) {
      startTrial(next_run, next_index++);
    }
    std::string progress;
    for (auto trial = active.begin(); trial != active.end();) {
      const auto snapshot = trial->handle->snapshot();
      const bool done = snapshot && (snapshot->status == RunStatus::kFinished ||
                                     snapshot->status == RunStatus::kStopped ||
                                     snapshot->status == RunStatus::kFailed);
      flushEvents(*runs[trial->run].store, states[trial->run], trial->index + 1, *trial->buffer);
      if (snapshot) {
        {
          const sim::ProfileScope timed(sim::ProfileSection::kStore);
          trial->recorder->observe(*snapshot);
        }
        char line[96];
        std::snprintf(line, sizeof(line), "  #%d %d/%d %.0fs", trial->number,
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
      const std::string eta =
          done_count > 0
              ? std::to_string(static_cast<int>(wall_s / done_count * (total - done_count))) + " s"
              : "-";
      std::fprintf(stderr, "\r\033[K%d/%d trials done, %d parts placed, ETA %s%s", done_count,
                   total, placed_so_far, eta.c_str(), progress.c_str());
    }
    if (!active.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  if (terminal) std::fprintf(stderr, "\r\033[K");
  std::vector<PoolRunOutcome> outcomes;
  for (RunState& state : states) outcomes.push_back(std::move(state.outcome));
  return outcomes;
}

}  // namespace evb::server
