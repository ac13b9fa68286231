// A campaign plan (docs/campaigns.md): scenarios x tree variants x operator modes x fault rates x
// seeds, expanded into trials and cut into chunks, each chunk one results store (and one Slurm
// array task). Everything a plan names is checked before anything runs.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "server/store/results_store.h"

namespace evb::server {

/// A plan that cannot be run; the message names the file, the field (a JSON pointer) and, where
/// it can be found, the line.
struct PlanError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// One trial of a campaign, with everything `evbsort run` would need for it.
struct CampaignTrial {
  std::string scenario;       // as the plan names it: the store's and the report's label
  std::string scenario_path;  // what the Run loads: a shipped name or an absolute path
  std::string operator_mode;  // a word of mission::toString(OperatorMode): none | sim
  double operator_faults = 0.0;
  std::string tree;       // the variant's label; "" for the scenario's own tree
  std::string tree_file;  // absolute path of its BT XML; "" for the scenario's own tree
  std::uint64_t seed = 1;

  /// The run record this trial is stored under (source "campaign"; no seeds).
  RunRecord record() const;
  bool operator==(const CampaignTrial&) const = default;
};

/// Options for the Slurm engine a plan may set (the command line adds to them).
struct SlurmPlanOptions {
  int cpus_per_task = 1;                 // each task runs its chunk's trials on this many threads
  std::string time_limit;                // sbatch --time, e.g. "02:00:00"; empty: the cluster's
  std::vector<std::string> sbatch_args;  // passed to sbatch as they are ("--partition=short")
};

struct CampaignPlan {
  std::string path;  // the plan file
  std::string name;
  int trials_per_chunk = 10;
  std::vector<CampaignTrial> trials;  // expanded, scenario-major, seeds innermost
  SlurmPlanOptions slurm;

  /// The trials of chunk `k` (from 0), `trials_per_chunk` consecutive trials each.
  std::vector<CampaignTrial> chunk(int k) const;
  int chunkCount() const;
};

/// Reads, checks and expands a plan file. Relative scenario and tree paths resolve against the
/// plan's folder first, then the project's assets/ (as a scenario's own paths do); scenarios and
/// trees are loaded once to check them. Throws PlanError.
CampaignPlan loadCampaignPlan(const std::string& path, const std::string& source_root);

/// The same from JSON text (`path` names it in messages; relative paths resolve against its
/// folder).
CampaignPlan parseCampaignPlan(const std::string& text, const std::string& path,
                               const std::string& source_root);

}  // namespace evb::server
