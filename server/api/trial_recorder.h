// Records one trial of a live run into the results store while it goes, so that a process killed
// mid-trial leaves behind what the trial did: its progress, every part of the trial from the first
// snapshot on (outcome "unfinished"), each part the moment it reaches its own bin, and the whole
// trial when it ends. Used by the server's run manager and by `evbsort run` alike.
#pragma once

#include <set>
#include <string>

#include "server/mission/run.h"
#include "server/store/results_store.h"

namespace evb::server {

/// Outcome of a part whose trial never ended (its process was stopped or killed first).
inline constexpr const char* kUnfinishedOutcome = "unfinished";

class TrialRecorder {
 public:
  /// `trial` numbers the run's trials from 1.
  TrialRecorder(ResultsStore& store, std::string run_id, int trial);

  /// Records what changed since the previous snapshot. Progress is written on a status change, a
  /// part placed, or each simulated second; a finished trial's status stays "running" in the store
  /// until `finish` gives the run its final one.
  void observe(const RunSnapshot& snapshot);
  /// Records the ended trial (one `trials[i]` of the report JSON); its rows replace the live ones.
  void finish(const std::string& trial_json);

  int trial() const { return trial_; }

 private:
  ResultsStore& store_;
  std::string run_id_;
  int trial_;
  bool parts_listed_ = false;
  std::string stored_status_;
  double stored_sim_time_s_ = -1.0;
  int stored_parts_placed_ = -1;
  std::set<std::string> placed_parts_;
};

}  // namespace evb::server
