#include "server/api/trial_recorder.h"

#include <utility>

namespace evb::server {

TrialRecorder::TrialRecorder(ResultsStore& store, std::string run_id, int trial)
    : store_(store), run_id_(std::move(run_id)), trial_(trial) {}

void TrialRecorder::observe(const RunSnapshot& snapshot) {
  const bool ended = snapshot.status == RunStatus::kFinished ||
                     snapshot.status == RunStatus::kStopped ||
                     snapshot.status == RunStatus::kFailed;
  // Every part is listed once, so that an interrupted trial still counts the parts it never got
  // to; a part is placed the moment it lies in its own bin (the trial's report may later say
  // otherwise, e.g. a part knocked out again, and its row then replaces this one).
  if (!parts_listed_ && !snapshot.parts.empty()) {
    for (const RunSnapshot::Part& part : snapshot.parts) {
      store_.recordPart(run_id_, StoredPart{trial_, part.id, part.part_class, kUnfinishedOutcome});
    }
    parts_listed_ = true;
  }
  for (const RunSnapshot::Part& part : snapshot.parts) {
    if (part.where.rfind("in_own_bin", 0) == 0 && placed_parts_.insert(part.id).second) {
      store_.recordPart(run_id_, StoredPart{trial_, part.id, part.part_class, "placed"});
    }
  }
  // Progress after the parts: the store never counts more placed parts than it lists.
  const std::string status = ended ? "running" : toString(snapshot.status);
  if (status != stored_status_ || snapshot.parts_placed != stored_parts_placed_ ||
      snapshot.sim_time_s >= stored_sim_time_s_ + 1.0) {
    store_.updateProgress(run_id_, status, snapshot.sim_time_s, snapshot.wall_time_s,
                          snapshot.parts_placed, snapshot.parts_total);
    stored_status_ = status;
    stored_parts_placed_ = snapshot.parts_placed;
    stored_sim_time_s_ = snapshot.sim_time_s;
  }
}

void TrialRecorder::finish(const std::string& trial_json) {
  store_.recordTrial(run_id_, trial_, trial_json);
}

}  // namespace evb::server
