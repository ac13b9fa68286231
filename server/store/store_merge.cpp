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

// A trial the target holds (or is about to: one of the source run being merged). Its figures are
// only needed when the same trial comes again, so they are computed then: a merge of new trials
// parses no trial JSON at all.
struct KnownTrial {
  std::string run_id;  // the target's run holding it; empty: pending, `trial` indexes the run's
  int trial = 0;       // trials being merged
  std::string where;   // as messages name it
};

// The figures of the target's trials, read a run at a time on first need.
class TargetFigures {
 public:
  explicit TargetFigures(const ResultsStore& target) : target_(target) {}
  std::size_t of(const std::string& run_id, int trial) {
    auto run = by_run_.find(run_id);
    if (run == by_run_.end()) {
      run = by_run_.emplace(run_id, std::map<int, std::size_t>{}).first;
      for (const StoredTrial& t : target_.trials(run_id)) run->second[t.trial] = figuresOf(t.json);
    }
    return run->second[trial];
  }

 private:
  const ResultsStore& target_;
  std::map<std::string, std::map<int, std::size_t>> by_run_;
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

MergeOutcome mergeStore(ResultsStore& target, const ResultsStore& source,
                        const std::string& source_name) {
  if (source.schemaVersion() > kStoreSchemaVersion) {
    throw StoreError(source_name + " has schema version " + std::to_string(source.schemaVersion()) +
                     ", " + target.path() + " and this build version " +
                     std::to_string(target.schemaVersion()) +
                     ": merge it with the evbsort that wrote it, or a newer one");
  }
  MergeOutcome outcome;
  std::map<std::string, KnownTrial> known;
  TargetFigures target_figures(target);
  for (const StoredRun& run : target.listRuns(kAllRuns)) {
    for (const StoredTrial& trial : target.trials(run.id)) {
      known.emplace(
          trialKey(run.record, seedOf(run, trial)),
          KnownTrial{run.id, trial.trial,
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

    std::vector<std::pair<int, int>> numbers;  // source trial -> trial in the target
    std::vector<std::string> pending;          // keys of the trials this run adds
    std::vector<std::uint64_t> seeds;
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
        const std::size_t theirs =
            other.run_id.empty() ? figuresOf(ended[static_cast<std::size_t>(other.trial)].json)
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
      known.emplace(key, KnownTrial{"", static_cast<int>(i), where});
      pending.push_back(key);
      numbers.emplace_back(trial.trial, static_cast<int>(numbers.size()) + 1);
      seeds.push_back(seed);
      last_added = i;
    }
    if (numbers.empty()) continue;

    RunRecord record = run->record;
    record.seeds = seeds;
    const std::string id = target.beginRun(record);
    // Rows, parts and events go from file to file inside SQLite; no trial JSON is parsed.
    target.copyTrials(source, run->id, id, numbers);
    for (std::size_t i = 0; i < pending.size(); ++i) {
      KnownTrial& added = known.at(pending[i]);
      added.run_id = id;
      added.trial = numbers[i].second;
    }
    outcome.trials_added += static_cast<int>(numbers.size());
    const json last = json::parse(ended[last_added].json, nullptr, false);
    if (last.is_object()) {
      target.updateProgress(id, "running", last.value("sim_time_s", 0.0),
                            last.value("wall_time_s", 0.0), 0, 0);
    }
    // A run that went on after the merged trials (stopped, failed, interrupted) keeps its status.
    // No report is stored: the store builds it from the trials when asked (runReport), so that a
    // merge neither parses nor writes the trials a second time.
    target.finishRun(id, run->status == "interrupted" ? "interrupted" : run->status, "",
                     run->failure);
    ++outcome.runs_added;
  }
  return outcome;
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
  try {
    ResultsStore store(written, fresh ? StoreAccess::kScratch : StoreAccess::kReadWrite);
    for (const std::string& path : sources) {
      // Read-only: a store a job is still writing is merged as far as it has come.
      const ResultsStore source(path, StoreAccess::kReadOnly);
      const MergeOutcome outcome = mergeStore(store, source, path);
      if (on_source) on_source(path, outcome);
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
