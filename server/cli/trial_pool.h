// Headless trials on up to N threads at once, recorded in results stores as they end: the pool of
// `evbsort campaign` (and of `evbsort run --jobs`'s kind). A trial depends only on its own
// configuration and seed, so what runs beside it changes nothing but its wall time.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "server/mission/mission_report.h"
#include "server/mission/run.h"
#include "server/store/results_store.h"

namespace evb::server {

/// One run of a store the pool fills: its record and the trials to run, each a Run of its own,
/// recorded as trials 1, 2, ... of one new run of `store`.
struct PoolRun {
  ResultsStore* store = nullptr;
  RunRecord record;               // its seeds are set from the trials
  std::vector<RunConfig> trials;  // in the order they are numbered
  std::string label;              // names the run in progress lines ("mini, sim"); may be empty
};

/// What became of one PoolRun.
struct PoolRunOutcome {
  std::string run_id;  // in its store
  MissionReport report;
  std::string report_json;          // toJson(report), as stored
  std::string status = "finished";  // finished | failed (a trial's run thread failed)
  std::string failure;
};

struct PoolOptions {
  int jobs = 1;
  bool quiet = false;  // no progress line
  /// Called on the pool's thread when trial `index` (from 0) of run `run` has ended, before it
  /// is recorded and its Run is destroyed (to read what else the Run knows, e.g. its profile).
  std::function<void(std::size_t run, int index, const Run& trial)> on_trial_ended;
};

/// Runs every trial of `runs`, at most `options.jobs` at once, in order of the runs and their
/// trials; each run of the stores is finished (status and report) as its last trial ends. Progress
/// goes to stderr; the store's work on this thread is timed as sim::ProfileSection::kStore when a
/// profile recording is open here. Throws std::invalid_argument for jobs < 1, and what creating a
/// Run throws (the run of that trial is then marked failed in its store).
std::vector<PoolRunOutcome> runTrialPool(std::vector<PoolRun>& runs, const PoolOptions& options);

}  // namespace evb::server
