// Merging results stores: the trials of many `evbsort run`s (one per machine, core or job-array
// task) into one store that `evbsort report` can read as a whole.
#pragma once

#include <string>
#include <vector>

#include "server/store/results_store.h"

namespace evb::server {

/// What a merge did. A trial is the same trial when scenario, operator mode, operator fault
/// probability and seed agree (the same inputs give the same run): recorded twice, it is kept
/// once if both records agree (wall-clock figures aside), and reported as a disagreement if not.
struct MergeOutcome {
  int runs_added = 0;
  int trials_added = 0;
  int duplicates_skipped = 0;  // the same trial, already in the target, agreeing
  int unfinished_skipped = 0;  // trials cut short (no report); a re-run records them again
  std::vector<std::string> disagreements;  // one sentence each, naming both records
};

/// Adds the ended trials of `source` (named `source_name` in messages) to `target`, each run of
/// the source becoming a new run of the target with the trials it adds, renumbered from 1, their
/// parts and their events. Throws StoreError when a store cannot be read or written.
MergeOutcome mergeStore(ResultsStore& target, const ResultsStore& source,
                        const std::string& source_name);

/// The key that names a trial across stores: "scenario|operator|faults|seed".
std::string trialKey(const RunRecord& record, std::uint64_t seed);

}  // namespace evb::server
