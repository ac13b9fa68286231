// Merging results stores (store_merge.h): which trials are new, which are the same trial again
// (and agree), and the copy of the new ones from file to file.
#include "server/store/store_merge.h"

#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

namespace evb::server {
namespace {

using nlohmann::json;

// Wall-clock figures depend on the machine, not on the trial.
json withoutWallTimes(const json& value) {
  if (value.is_object()) {
    json out = json::object();
    for (const auto& [key, item] : value.items()) {
      if (key.find("wall") == std::string::npos) out[key] = withoutWallTimes(item);
    }
    return out;
  }
  if (value.is_array()) {
    json out = json::array();
    for (const json& item : value) out.push_back(withoutWallTimes(item));
    return out;
  }
  return value;
}

std::size_t figuresOf(const std::string& trial_json) {
  return std::hash<std::string>{}(withoutWallTimes(json::parse(trial_json, nullptr, false)).dump());
}

std::uint64_t seedOf(const StoredRun& run, const StoredTrial& trial) {
  // Trials recorded before their JSON named the seed have 0 there: the run's list has it.
  const std::size_t index = trial.trial > 0 ? static_cast<std::size_t>(trial.trial - 1) : 0;
  if (trial.seed == 0 && index < run.record.seeds.size()) return run.record.seeds[index];
  return trial.seed;
}

// A trial the target holds, or one of the source that the merge adds. Its figures are only
// needed when the same trial comes again, so they are computed then: a merge of new trials parses
// no trial JSON at all.
struct KnownTrial {
  bool in_source = false;  // a trial of the source (by its number there) the merge adds
  std::string run_id;
  int trial = 0;
  std::string where;  // as messages name it
};

// The figures of a store's trials, read a run at a time on first need.
class StoreFigures {
 public:
  explicit StoreFigures(const ResultsStore& store) : store_(store) {}
  std::size_t of(const std::string& run_id, int trial) {
    auto run = by_run_.find(run_id);
    if (run == by_run_.end()) {
      run = by_run_.emplace(run_id, std::map<int, std::size_t>{}).first;
      for (const StoredTrial& t : store_.trials(run_id)) run->second[t.trial] = figuresOf(t.json);
    }
    return run->second[trial];
  }

 private:
  const ResultsStore& store_;
  std::map<std::string, std::map<int, std::size_t>> by_run_;
};

// What a merge adds from one source run: its trials (source number -> number in the target) and
// what the new run's row says.
struct RunPlan {
  StoredRun run;
  std::vector<std::pair<int, int>> numbers;
  std::vector<std::uint64_t> seeds;
  bool has_progress = false;  // the last added trial's JSON gave the times below
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;
};

struct MergePlan {
  std::vector<RunPlan> runs;
  MergeOutcome outcome;
};

constexpr int kAllRuns = 1 << 30;

}  // namespace

std::string trialKey(const RunRecord& record, std::uint64_t seed) {
  char faults[32];
  std::snprintf(faults, sizeof(faults), "%.6g", record.operator_fault_probability);
  std::string key =
      record.scenario + "|" + record.operator_mode + "|" + faults + "|" + std::to_string(seed);
  // The scenario's own tree keeps the key of stores written before trees could vary.
  if (!record.tree.empty()) key += "|tree=" + record.tree;
  return key;
}

namespace {

// Decides which trials of `source` are new to `target` and which are the same trial again
// (agreeing or not), writing nothing.
MergePlan planMerge(const ResultsStore& target, const ResultsStore& source,
                    const std::string& source_name) {
  if (source.schemaVersion() > kStoreSchemaVersion) {
    throw StoreError(source_name + " has schema version " + std::to_string(source.schemaVersion()) +
                     ", " + target.path() + " and this build version " +
                     std::to_string(target.schemaVersion()) +
                     ": merge it with the evbsort that wrote it, or a newer one");
  }
  MergePlan plan;
  MergeOutcome& outcome = plan.outcome;
  std::map<std::string, KnownTrial> known;
  StoreFigures target_figures(target), source_figures(source);
  for (const StoredRun& run : target.listRuns(kAllRuns)) {
    for (const StoredTrial& trial : target.trials(run.id)) {
      known.emplace(
          trialKey(run.record, seedOf(run, trial)),
          KnownTrial{false, run.id, trial.trial,
                     target.path() + " run " + run.id + " trial " + std::to_string(trial.trial)});
    }
  }
  // Oldest first, so that the merged store lists runs in the order they were made.
  std::vector<StoredRun> runs = source.listRuns(kAllRuns);
  for (auto run = runs.rbegin(); run != runs.rend(); ++run) {
    const std::vector<StoredTrial> ended = source.trials(run->id);
    // Trials with parts but no row in `trials` were cut short (a killed process).
    std::set<int> ended_numbers, cut_short;
    for (const StoredTrial& trial : ended) ended_numbers.insert(trial.trial);
    for (const StoredPart& part : source.parts(run->id)) {
      if (!ended_numbers.contains(part.trial)) cut_short.insert(part.trial);
    }
    outcome.unfinished_skipped += static_cast<int>(cut_short.size());

    RunPlan added{*run, {}, {}};
    std::size_t last_added = 0;
    for (std::size_t i = 0; i < ended.size(); ++i) {
      const StoredTrial& trial = ended[i];
      const std::uint64_t seed = seedOf(*run, trial);
      const std::string key = trialKey(run->record, seed);
      const std::string where =
          source_name + " run " + run->id + " trial " + std::to_string(trial.trial);
      auto found = known.find(key);
      if (found != known.end()) {
        const KnownTrial& other = found->second;
        const std::size_t theirs = other.in_source ? source_figures.of(other.run_id, other.trial)
                                                   : target_figures.of(other.run_id, other.trial);
        if (theirs == figuresOf(trial.json)) {
          ++outcome.duplicates_skipped;
        } else {
          outcome.disagreements.push_back(
              where + " (scenario " + run->record.scenario + ", operator " +
              run->record.operator_mode +
              (run->record.tree.empty() ? "" : ", tree " + run->record.tree) + ", seed " +
              std::to_string(seed) + ") disagrees with " + other.where +
              ": the same trial gave other results");
        }
        continue;
      }
      known.emplace(key, KnownTrial{true, run->id, trial.trial, where});
      added.numbers.emplace_back(trial.trial, static_cast<int>(added.numbers.size()) + 1);
      added.seeds.push_back(seed);
      last_added = i;
    }
    if (added.numbers.empty()) continue;
    const json last = json::parse(ended[last_added].json, nullptr, false);
    if (last.is_object()) {
      added.has_progress = true;
      added.sim_time_s = last.value("sim_time_s", 0.0);
      added.wall_time_s = last.value("wall_time_s", 0.0);
    }
    outcome.trials_added += static_cast<int>(added.numbers.size());
    ++outcome.runs_added;
    plan.runs.push_back(std::move(added));
  }
  return plan;
}

// True when the target after the merge holds the source's runs 1..k with their trials 1..n_i, at
// the same numbers: then the source's file, trimmed of the rest, is the merged store.
bool keepsNumbers(const ResultsStore& target, const MergePlan& plan) {
  if (!target.listRuns(1).empty()) return false;
  for (std::size_t r = 0; r < plan.runs.size(); ++r) {
    if (plan.runs[r].run.id != std::to_string(r + 1)) return false;
    const auto& numbers = plan.runs[r].numbers;
    for (std::size_t i = 0; i < numbers.size(); ++i) {
      const int n = static_cast<int>(i) + 1;
      if (numbers[i] != std::pair<int, int>{n, n}) return false;
    }
  }
  return true;
}

// Writes the plan into `target`: a new run per planned run, with its trials, parts and events
// copied (or, `in_place`, already there at the same numbers). Each run's row ends as the source's
// status with no stored report: the store builds it from the trials when asked (runReport), so
// that a merge neither parses nor writes the trials a second time.
void applyMerge(ResultsStore& target, const ResultsStore& source, const MergePlan& plan,
                bool in_place) {
  if (in_place) {
    std::vector<int> trials;
    for (const RunPlan& run : plan.runs) trials.push_back(static_cast<int>(run.numbers.size()));
    target.keepOnly(trials);
  }
  for (const RunPlan& planned : plan.runs) {
    RunRecord record = planned.run.record;
    record.seeds = planned.seeds;
    std::string id;
    if (in_place) {
      id = planned.run.id;
      target.restartRun(id, record);
    } else {
      id = target.beginRun(record);
      // Rows, parts and events go from file to file inside SQLite; no trial JSON is parsed.
      target.copyTrials(source, planned.run.id, id, planned.numbers);
    }
    if (planned.has_progress) {
      target.updateProgress(id, "running", planned.sim_time_s, planned.wall_time_s, 0, 0);
    }
    // A run that went on after the merged trials (stopped, failed, interrupted) keeps its status.
    target.finishRun(id, planned.run.status, "", planned.run.failure);
  }
}

}  // namespace

MergeOutcome mergeStore(ResultsStore& target, const ResultsStore& source,
                        const std::string& source_name) {
  MergePlan plan = planMerge(target, source, source_name);
  applyMerge(target, source, plan, false);
  return std::move(plan.outcome);
}

void mergeStoreFiles(
    const std::string& target, const std::vector<std::string>& sources,
    const std::function<void(const std::string& source, const MergeOutcome&)>& on_source) {
  namespace fs = std::filesystem;
  for (const std::string& path : sources) {
    if (fs::exists(path) && fs::exists(target) && fs::equivalent(path, target)) {
      throw StoreError(path + " is the target store itself");
    }
  }
  const bool fresh = !fs::exists(target);
  const std::string written = fresh ? target + ".partial" : target;
  if (fresh) {
    for (const char* suffix : {"", "-journal", "-wal", "-shm"}) fs::remove(written + suffix);
  }
  // The sources' sizes on disk, their WAL included.
  std::uintmax_t first_bytes = 0, all_bytes = 0;
  for (std::size_t k = 0; k < sources.size(); ++k) {
    for (const char* suffix : {"", "-wal"}) {
      std::error_code error;
      const std::uintmax_t bytes = fs::file_size(sources[k] + suffix, error);
      if (error) continue;
      all_bytes += bytes;
      if (k == 0) first_bytes += bytes;
    }
  }
  try {
    ResultsStore store(written, fresh ? StoreAccess::kScratch : StoreAccess::kReadWrite);
    for (std::size_t k = 0; k < sources.size(); ++k) {
      const std::string& path = sources[k];
      // Read-only: a store a job is still writing is merged as far as it has come.
      const ResultsStore source(path, StoreAccess::kReadOnly);
      MergePlan plan = planMerge(store, source, path);
      // The first source into a new store, when it keeps its numbers: its file is copied page by
      // page and trimmed, much faster than copying its events row by row (docs/benchmarks.md).
      // The copy keeps the source's page size, though, and the later sources then go row by row
      // into 4 KiB pages instead of 16 KiB ones, about 30% slower: so only when it is a big part.
      const bool in_place = fresh && k == 0 && 4 * first_bytes >= all_bytes &&
                            source.hasCurrentTables() && keepsNumbers(store, plan);
      if (in_place) store.replaceWithCopyOf(source);
      applyMerge(store, source, plan, in_place);
      if (on_source) on_source(path, plan.outcome);
    }
  } catch (...) {
    if (fresh) fs::remove(written);
    throw;
  }
  if (fresh) {
    std::error_code error;
    fs::rename(written, target, error);
    if (error)
      throw StoreError("cannot rename " + written + " to " + target + ": " + error.message());
  }
}

}  // namespace evb::server
