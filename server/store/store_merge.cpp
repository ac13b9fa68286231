#include "server/store/store_merge.h"

#include <cstdio>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>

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

struct KnownTrial {
  std::size_t figures = 0;  // a hash of the trial JSON without wall times (compact, as a merge
                            // may hold thousands of trials)
  std::string where;
};

std::size_t figuresOf(const json& doc) {
  return std::hash<std::string>{}(withoutWallTimes(doc).dump());
}

std::uint64_t seedOf(const StoredRun& run, const StoredTrial& trial, const json& doc) {
  if (doc.contains("seed") && doc["seed"].is_number_unsigned())
    return doc["seed"].get<std::uint64_t>();
  const std::size_t index = trial.trial > 0 ? static_cast<std::size_t>(trial.trial - 1) : 0;
  return index < run.record.seeds.size() ? run.record.seeds[index] : 0;
}

constexpr int kAllRuns = 1 << 30;

}  // namespace

std::string trialKey(const RunRecord& record, std::uint64_t seed) {
  char faults[32];
  std::snprintf(faults, sizeof(faults), "%.6g", record.operator_fault_probability);
  return record.scenario + "|" + record.operator_mode + "|" + faults + "|" + std::to_string(seed);
}

MergeOutcome mergeStore(ResultsStore& target, const ResultsStore& source,
                        const std::string& source_name) {
  MergeOutcome outcome;
  std::map<std::string, KnownTrial> known;
  for (const StoredRun& run : target.listRuns(kAllRuns)) {
    for (const StoredTrial& trial : target.trials(run.id)) {
      const json doc = json::parse(trial.json, nullptr, false);
      known.emplace(trialKey(run.record, seedOf(run, trial, doc)),
                    KnownTrial{figuresOf(doc), target.path() + " run " + run.id + " trial " +
                                                   std::to_string(trial.trial)});
    }
  }
  // Oldest first, so that the merged store lists runs in the order they were made.
  std::vector<StoredRun> runs = source.listRuns(kAllRuns);
  for (auto run = runs.rbegin(); run != runs.rend(); ++run) {
    std::vector<StoredTrial> ended = source.trials(run->id);
    std::map<int, bool> has_parts;
    for (const StoredPart& part : source.parts(run->id)) has_parts[part.trial] = true;
    for (const auto& [trial, unused] : has_parts) {
      bool is_ended = false;
      for (const StoredTrial& t : ended) is_ended = is_ended || t.trial == trial;
      if (!is_ended) ++outcome.unfinished_skipped;
    }
    std::vector<std::pair<StoredTrial, std::uint64_t>> to_add;
    for (const StoredTrial& trial : ended) {
      const json doc = json::parse(trial.json, nullptr, false);
      const std::uint64_t seed = seedOf(*run, trial, doc);
      const std::string key = trialKey(run->record, seed);
      const std::string where =
          source_name + " run " + run->id + " trial " + std::to_string(trial.trial);
      auto found = known.find(key);
      if (found != known.end()) {
        if (found->second.figures == figuresOf(doc)) {
          ++outcome.duplicates_skipped;
        } else {
          outcome.disagreements.push_back(
              where + " (scenario " + run->record.scenario + ", operator " +
              run->record.operator_mode + ", seed " + std::to_string(seed) + ") disagrees with " +
              found->second.where + ": the same trial gave other results");
        }
        continue;
      }
      known.emplace(key, KnownTrial{figuresOf(doc), where});
      to_add.emplace_back(trial, seed);
    }
    if (to_add.empty()) continue;

    RunRecord record = run->record;
    record.seeds.clear();
    for (const auto& [trial, seed] : to_add) record.seeds.push_back(seed);
    const std::string id = target.beginRun(record);
    json report = {
        {"scenario", record.scenario}, {"seeds", record.seeds}, {"trials", json::array()}};
    // The source run's events, read once and sorted out by trial.
    std::map<int, std::vector<StoredEvent>> events_by_trial;
    for (std::uint64_t after = 0;;) {
      std::vector<StoredEvent> events = source.events(run->id, after, 5000);
      if (events.empty()) break;
      after = events.back().sequence;
      for (StoredEvent& event : events) events_by_trial[event.trial].push_back(std::move(event));
    }
    for (std::size_t i = 0; i < to_add.size(); ++i) {
      const StoredTrial& trial = to_add[i].first;
      const int number = static_cast<int>(i) + 1;
      target.recordTrial(id, number, trial.json);
      report["trials"].push_back(json::parse(trial.json, nullptr, false));
      // The trial's events, renumbered with it; sequences stay those of the source run.
      std::vector<StoredEvent>& events = events_by_trial[trial.trial];
      for (StoredEvent& event : events) event.trial = number;
      target.appendEvents(id, events);
      ++outcome.trials_added;
    }
    const json last = report["trials"].back();
    target.updateProgress(id, "running", last.value("sim_time_s", 0.0),
                          last.value("wall_time_s", 0.0), 0, 0);
    // A run that went on after the merged trials (stopped, failed, interrupted) keeps its status;
    // its report is the one of the trials merged.
    target.finishRun(id, run->status == "interrupted" ? "interrupted" : run->status,
                     summarizeReport(report.dump()), run->failure);
    ++outcome.runs_added;
  }
  return outcome;
}

}  // namespace evb::server
