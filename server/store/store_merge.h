// Merging results stores: the trials of many `evbsort run`s (one per machine, core or job-array
// task) into one store that `evbsort report` can read as a whole.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "server/store/results_store.h"

namespace evb::server {

/// What a merge did. A trial is the same trial when scenario, operator mode, operator fault
/// probability, tree variant and seed agree (the same inputs give the same run): recorded twice,
/// it is kept once if both records agree (wall-clock figures aside), and reported as a
/// disagreement if not.
struct MergeOutcome {
  int runs_added = 0;
  int trials_added = 0;
  int duplicates_skipped = 0;  // the same trial, already in the target, agreeing
  int unfinished_skipped = 0;  // trials cut short (no report); a re-run records them again
  std::vector<std::string> disagreements;  // one sentence each, naming both records
};

/// Adds the ended trials of `source` (named `source_name` in messages) to `target`, each run of
/// the source becoming a new run of the target with the trials it adds, renumbered from 1, their
/// parts and their events. Throws StoreError when a store cannot be read or written, and when
/// `source` has a newer schema version than this build knows (the message names both versions);
/// older versions are read as they are.
MergeOutcome mergeStore(ResultsStore& target, const ResultsStore& source,
                        const std::string& source_name);

/// Merges the store files `sources` into the store file `target`, in order, calling `on_source`
/// after each. A target that does not exist yet is built beside it (TARGET.partial, without a
/// journal on disk) and renamed into place once whole, so it appears complete or not at all; an
/// existing one is added to in place. Throws StoreError, also for a source that is the target.
void mergeStoreFiles(
    const std::string& target, const std::vector<std::string>& sources,
    const std::function<void(const std::string& source, const MergeOutcome&)>& on_source);

/// The key that names a trial across stores: "scenario|operator|faults|seed", then "|tree=T" for
/// a tree variant.
std::string trialKey(const RunRecord& record, std::uint64_t seed);

}  // namespace evb::server
