// A campaign's folder and its engines (docs/campaigns.md). The folder holds the expanded plan
// (campaign.json), one results store per chunk of trials (chunk-K.db), the merged store (all.db)
// and, for Slurm, the batch script and the tasks' logs. What is done is read from the chunk
// stores themselves: a chunk is done when every one of its trials has ended in its store.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "server/cli/campaign_plan.h"

namespace evb::server {

/// A failure of a campaign command that is not the plan's (a folder of another plan, sbatch
/// missing or failing, a corrupt chunk store); the message says what and where.
struct CampaignError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// One submission of chunks to an engine.
struct CampaignSubmission {
  std::string engine;  // "local" | "slurm"
  std::string job_id;  // the Slurm array job ("" for local)
  std::string merge_job_id;
  std::vector<int> chunks;
  std::string at;  // ISO 8601 UTC
};

/// The campaign as its folder records it (campaign.json).
struct CampaignManifest {
  std::string dir;  // the folder (absolute)
  std::string plan_path;
  std::string name;
  std::string source_root;  // the project the trials load their assets from
  std::string evbsort;      // the executable the Slurm tasks run
  std::vector<std::vector<CampaignTrial>> chunks;
  SlurmPlanOptions slurm;
  std::vector<CampaignSubmission> submissions;

  int trialCount() const;
  /// The latest submission that covered `chunk`, if any.
  const CampaignSubmission* lastSubmission(int chunk) const;
};

/// The manifest of `plan` for folder `dir`: if the folder already holds a campaign, it must be
/// the same trials in the same chunks (then its submissions are kept: a resume), else
/// CampaignError. Creates the folder and writes campaign.json.
CampaignManifest prepareCampaignFolder(const CampaignPlan& plan, const std::string& dir,
                                       const std::string& source_root, const std::string& evbsort);
/// Reads DIR/campaign.json; CampaignError if there is none or it is not one.
CampaignManifest readCampaignManifest(const std::string& dir);
/// Writes DIR/campaign.json (whole or not at all: through a file beside it and a rename).
void writeCampaignManifest(const CampaignManifest& manifest);

std::string chunkStorePath(const std::string& dir, int chunk);
std::string mergedStorePath(const std::string& dir);

/// How far a chunk has come, from its store.
struct ChunkProgress {
  int chunk = 0;
  int trials = 0;     // in the plan
  int ended = 0;      // recorded in its store
  int cut_short = 0;  // trials begun but not ended (a killed or failed task)
  bool store_exists = false;
  bool done() const { return ended == trials; }
};
ChunkProgress chunkProgress(const CampaignManifest& manifest, int chunk);

/// Runs the trials of `chunks` that have not ended yet (all of them on one pool of `jobs`
/// threads), each recorded in its chunk's store. Returns true when every trial ended without
/// its run thread failing.
bool runCampaignChunks(const CampaignManifest& manifest, const std::vector<int>& chunks, int jobs,
                       bool quiet);

/// What mergeCampaign did.
struct CampaignMerge {
  int chunks_merged = 0;
  int trials = 0;
  int cut_short = 0;
  std::vector<std::string> problems;  // disagreements, unreadable chunk stores
};
/// Builds DIR/all.db afresh from every chunk store there is (whole ones and the ended trials of
/// partial ones), replacing the previous one only once it is complete.
CampaignMerge mergeCampaign(const CampaignManifest& manifest);

// ------------------------------------------------------------------------------------ Slurm

/// The state of one array task as Slurm reports it ("PENDING", "RUNNING", "COMPLETED",
/// "FAILED", "CANCELLED", ...), by chunk; empty when Slurm cannot be asked.
struct SlurmStates {
  bool available = false;  // squeue or sacct answered
  std::string source;      // "squeue", "sacct" or "squeue+sacct"
  std::map<int, std::string> by_chunk;
};
SlurmStates querySlurm(const CampaignManifest& manifest);

/// Whether a Slurm state is a task that has not ended (it will still write its chunk).
bool slurmStateActive(const std::string& state);

/// Options of a Slurm submission (the plan's, plus the command line's).
struct SlurmSubmitOptions {
  SlurmPlanOptions plan;
  std::vector<std::string> extra_sbatch_args;
  bool merge_job = true;  // a job that merges the chunks once the array has ended
};

/// Writes DIR/campaign.sbatch and submits `chunks` as one job array (sbatch --array), then the
/// merge job; records the submission in the manifest. CampaignError naming the command when
/// sbatch is missing or fails.
CampaignSubmission submitSlurm(CampaignManifest& manifest, const std::vector<int>& chunks,
                               const SlurmSubmitOptions& options);

/// "0-3,5,7-8": the chunks as sbatch --array takes them.
std::string arraySpec(const std::vector<int>& chunks);

/// Runs a program (no shell) and gives its exit code and output; 127 when it cannot be started.
int runProgram(const std::vector<std::string>& argv, std::string* out, std::string* err = nullptr);
/// Whether `program` is an executable on PATH.
bool onPath(const std::string& program);

}  // namespace evb::server
