// `evbsort campaign PLAN --out DIR [--engine local|slurm]`, `campaign status DIR`, `campaign merge
// DIR` and `campaign task DIR --chunk K` (what a Slurm array task runs): trial campaigns of
// docs/campaigns.md, run on this machine's cores or as a Slurm job array, resumed where they
// stopped.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <thread>

#include "server/cli/campaign.h"
#include "server/cli/campaign_plan.h"
#include "server/cli/commands.h"
#include "server/cli/scenario_generator.h"

namespace evb::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kReportFields = "scenario,operator,tree";

struct CampaignOptions {
  std::string plan;
  std::string dir;
  std::string engine = "local";
  int jobs = 0;              // 0: the machine's cores
  int trials_per_chunk = 0;  // 0: the plan's
  std::vector<std::string> sbatch_args;
  bool wait = false;
  bool no_merge_job = false;
  bool dry_run = false;
  bool quiet = false;
  bool json = false;
  int chunk = -1;
  std::string by = kReportFields;
};

std::string selfExecutable() {
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  return error ? std::string("evbsort") : self.string();
}

int defaultJobs() { return std::max(1u, std::thread::hardware_concurrency()); }

// One chunk's state for `status`: done, running, pending (queued or not run yet) or failed.
struct ChunkState {
  ChunkProgress progress;
  std::string state;
  std::string job;   // "123_4"
  std::string note;  // Slurm's word, or why
};

std::vector<ChunkState> chunkStates(const CampaignManifest& manifest, const SlurmStates& slurm) {
  std::vector<ChunkState> out;
  for (int k = 0; k < static_cast<int>(manifest.chunks.size()); ++k) {
    ChunkState c;
    std::string unreadable;
    try {
      c.progress = chunkProgress(manifest, k);
    } catch (const CampaignError& error) {
      // A store still being written on another host of a shared filesystem may not open here.
      c.progress.chunk = k;
      c.progress.trials = static_cast<int>(manifest.chunks[static_cast<std::size_t>(k)].size());
      unreadable = error.what();
    }
    const CampaignSubmission* last = manifest.lastSubmission(k);
    const bool on_slurm = last != nullptr && last->engine == "slurm";
    if (on_slurm) c.job = last->job_id + "_" + std::to_string(k);
    const auto known = slurm.by_chunk.find(k);
    if (known != slurm.by_chunk.end()) c.note = known->second;
    if (c.progress.done()) {
      c.state = "done";
    } else if (on_slurm && known != slurm.by_chunk.end() && slurmStateActive(known->second)) {
      c.state = known->second == "PENDING" ? "pending" : "running";
    } else if (on_slurm && slurm.available) {
      // Its task has left the queue without ending every trial: it failed, was cancelled or
      // killed, or ran out of time.
      c.state = "failed";
      if (c.note.empty()) c.note = "ended, trials missing";
    } else if (on_slurm) {
      c.state = "pending";
      c.note = "no squeue/sacct here: job state unknown";
    } else {
      c.state = "pending";
      if (c.progress.ended > 0 || c.progress.cut_short > 0) c.note = "partial";
    }
    if (!unreadable.empty()) c.note += (c.note.empty() ? "" : "; ") + unreadable;
    out.push_back(std::move(c));
  }
  return out;
}

int printStatus(const CampaignManifest& manifest, bool as_json) {
  const SlurmStates slurm = querySlurm(manifest);
  const std::vector<ChunkState> states = chunkStates(manifest, slurm);
  std::map<std::string, int> counts;
  int ended = 0;
  for (const ChunkState& c : states) {
    ++counts[c.state];
    ended += c.progress.ended;
  }
  const std::string merged = mergedStorePath(manifest.dir);
  if (as_json) {
    json chunks = json::array();
    for (const ChunkState& c : states) {
      chunks.push_back({{"chunk", c.progress.chunk},
                        {"trials", c.progress.trials},
                        {"ended", c.progress.ended},
                        {"cut_short", c.progress.cut_short},
                        {"state", c.state},
                        {"job", c.job},
                        {"note", c.note}});
    }
    std::cout << json{{"dir", manifest.dir},
                      {"plan", manifest.plan_path},
                      {"trials", manifest.trialCount()},
                      {"ended", ended},
                      {"chunks", chunks},
                      {"done", counts["done"]},
                      {"running", counts["running"]},
                      {"pending", counts["pending"]},
                      {"failed", counts["failed"]},
                      {"slurm", slurm.available ? slurm.source : ""},
                      {"merged", fs::exists(merged) ? merged : ""}}
                     .dump(2)
              << '\n';
    return 0;
  }
  std::printf("campaign %s (%s): %d trials in %zu chunks\n", manifest.dir.c_str(),
              manifest.plan_path.c_str(), manifest.trialCount(), manifest.chunks.size());
  std::printf("%6s %9s  %-8s %-14s %s\n", "chunk", "trials", "state", "job", "note");
  for (const ChunkState& c : states) {
    const std::string fraction =
        std::to_string(c.progress.ended) + "/" + std::to_string(c.progress.trials);
    std::string note = c.note;
    if (c.progress.cut_short > 0) {
      note += std::string(note.empty() ? "" : "; ") + std::to_string(c.progress.cut_short) +
              " cut short";
    }
    std::printf("%6d %9s  %-8s %-14s %s\n", c.progress.chunk, fraction.c_str(), c.state.c_str(),
                c.job.empty() ? "-" : c.job.c_str(), note.c_str());
  }
  std::printf("%d/%d trials ended; chunks: %d done, %d running, %d pending, %d failed%s\n", ended,
              manifest.trialCount(), counts["done"], counts["running"], counts["pending"],
              counts["failed"],
              slurm.available ? (" (Slurm states from " + slurm.source + ")").c_str() : "");
  if (fs::exists(merged)) std::printf("merged store: %s\n", merged.c_str());
  if (counts["failed"] > 0 || counts["pending"] > 0) {
    std::printf("run the campaign again to run what is missing (only those chunks)\n");
  }
  return 0;
}

// Merges the chunk stores into all.db, prints the merge and the report; the exit code.
int mergeAndReport(const CampaignManifest& manifest, const std::string& by) {
  const CampaignMerge merge = mergeCampaign(manifest);
  std::printf("merged %d trials of %d chunk stores into %s%s\n", merge.trials, merge.chunks_merged,
              mergedStorePath(manifest.dir).c_str(),
              merge.cut_short > 0
                  ? (" (" + std::to_string(merge.cut_short) + " cut short left out)").c_str()
                  : "");
  for (const std::string& problem : merge.problems) {
    std::fprintf(stderr, "evbsort campaign: %s\n", problem.c_str());
  }
  std::printf("\n");
  std::fflush(stdout);
  const int report = printStoreReport(mergedStorePath(manifest.dir), by, false, "");
  int missing = 0;
  for (int k = 0; k < static_cast<int>(manifest.chunks.size()); ++k) {
    const ChunkProgress p = chunkProgress(manifest, k);
    missing += p.trials - p.ended;
  }
  if (missing > 0) {
    std::printf("%d of %d trials have not ended: `evbsort campaign status %s` says where\n",
                missing, manifest.trialCount(), manifest.dir.c_str());
  }
  return merge.problems.empty() && report == 0 && missing == 0 ? 0 : 1;
}

int runCampaign(const CampaignOptions& o, const GlobalOptions& globals) {
  if (o.plan.empty()) {
    throw std::invalid_argument(
        "give a plan file (evbsort campaign PLAN --out DIR), or one of "
        "status, merge, task");
  }
  if (o.dir.empty() && !o.dry_run) throw std::invalid_argument("--out DIR is required");
  if (o.jobs < 0) throw std::invalid_argument("--jobs must be at least 1");
  CampaignPlan plan = loadCampaignPlan(o.plan, globals.source_root);
  if (o.trials_per_chunk > 0) plan.trials_per_chunk = o.trials_per_chunk;
  if (o.dry_run) {
    std::printf("%s: %zu trials in %d chunks of up to %d\n", o.plan.c_str(), plan.trials.size(),
                plan.chunkCount(), plan.trials_per_chunk);
    for (int k = 0; k < plan.chunkCount(); ++k) {
      for (const CampaignTrial& t : plan.chunk(k)) {
        std::printf("chunk %d: scenario %s, tree %s, operator %s, faults %g, seed %llu\n", k,
                    t.scenario.c_str(), t.tree.empty() ? "default" : t.tree.c_str(),
                    t.operator_mode.c_str(), t.operator_faults,
                    static_cast<unsigned long long>(t.seed));
      }
    }
    return 0;
  }
  // Generated layouts (gen:S) live in the campaign's folder, which the Slurm nodes see: the
  // trials name DIR/scenarios/gen_S.json (campaign.json records it), and the files are written
  // once the folder is known to be this campaign's.
  const std::string layouts_dir = (fs::path(o.dir) / "scenarios").string();
  std::set<std::uint64_t> layouts;
  for (CampaignTrial& trial : plan.trials) {
    if (const std::optional<std::uint64_t> seed = generatedLayoutSeed(trial.scenario_path)) {
      trial.scenario_path = generatedScenarioPath(*seed, layouts_dir);
      layouts.insert(*seed);
    }
  }
  CampaignManifest manifest =
      prepareCampaignFolder(plan, o.dir, globals.source_root, selfExecutable());
  if (!layouts.empty()) {
    const ScenarioGenerator generator(globals.source_root);
    for (std::uint64_t seed : layouts) {
      bool kept = false;
      const std::string path =
          writeGeneratedScenario(generator, seed, layouts_dir, /*replace_other=*/false, &kept);
      if (kept) {
        std::fprintf(stderr,
                     "evbsort campaign: %s is kept: this build generates seed %llu differently, "
                     "and the campaign's trials run on the layout they began with\n",
                     path.c_str(), static_cast<unsigned long long>(seed));
      }
    }
  }
  std::vector<int> missing;
  int ended = 0;
  for (int k = 0; k < static_cast<int>(manifest.chunks.size()); ++k) {
    const ChunkProgress p = chunkProgress(manifest, k);
    ended += p.ended;
    if (!p.done()) missing.push_back(k);
  }
  std::printf("campaign %s: %d trials in %zu chunks; %d ended before, %zu chunks to run\n",
              manifest.dir.c_str(), manifest.trialCount(), manifest.chunks.size(), ended,
              missing.size());
  std::fflush(stdout);

  if (o.engine == "local") {
    const int jobs = o.jobs > 0 ? o.jobs : defaultJobs();
    bool finished = true;
    if (!missing.empty()) {
      manifest.submissions.push_back({"local", "", "", missing, ""});
      writeCampaignManifest(manifest);
      finished = runCampaignChunks(manifest, missing, jobs, o.quiet);
    }
    const int code = mergeAndReport(manifest, o.by);
    return finished ? code : 1;
  }

  // Slurm: chunks whose task is still queued or running are left to it.
  const SlurmStates slurm = querySlurm(manifest);
  std::vector<int> to_submit;
  std::vector<int> active;
  for (int k : missing) {
    const auto state = slurm.by_chunk.find(k);
    if (state != slurm.by_chunk.end() && slurmStateActive(state->second)) {
      active.push_back(k);
    } else {
      to_submit.push_back(k);
    }
  }
  if (!active.empty()) {
    std::printf("%zu chunks are still queued or running (%s): left to their tasks\n", active.size(),
                arraySpec(active).c_str());
  }
  if (missing.empty()) return mergeAndReport(manifest, o.by);
  std::vector<std::string> wait_for = {};
  if (!to_submit.empty()) {
    SlurmSubmitOptions submit;
    submit.plan = manifest.slurm;
    submit.extra_sbatch_args = o.sbatch_args;
    submit.merge_job = !o.wait && !o.no_merge_job;
    const CampaignSubmission submission = submitSlurm(manifest, to_submit, submit);
    std::printf("submitted job array %s: tasks %s (one per chunk), logs in %s/logs\n",
                submission.job_id.c_str(), arraySpec(to_submit).c_str(), manifest.dir.c_str());
    if (!submission.merge_job_id.empty()) {
      std::printf("merge job %s writes %s once they have ended\n", submission.merge_job_id.c_str(),
                  mergedStorePath(manifest.dir).c_str());
    }
  }
  if (!o.wait) {
    std::printf("follow it with: evbsort campaign status %s\n", manifest.dir.c_str());
    return 0;
  }
  // --wait: until no chunk's task is queued or running, then the merge and the report here.
  for (;;) {
    const SlurmStates now = querySlurm(manifest);
    if (!now.available) {
      throw CampaignError(
          "--wait: neither squeue nor sacct answers, so the tasks cannot be followed");
    }
    bool any_active = false;
    for (int k : missing) {
      const auto state = now.by_chunk.find(k);
      any_active = any_active || (state != now.by_chunk.end() && slurmStateActive(state->second));
    }
    if (!any_active) break;
    std::this_thread::sleep_for(std::chrono::seconds(2));
  }
  printStatus(manifest, false);
  std::printf("\n");
  return mergeAndReport(manifest, o.by);
}

}  // namespace

void addCampaignCommand(CLI::App& app, const GlobalOptions& globals, Action& action) {
  auto o = std::make_shared<CampaignOptions>();
  CLI::App* campaign = app.add_subcommand(
      "campaign",
      "Run a plan of trials (scenarios x trees x operators x seeds) here or as a Slurm job array");
  campaign->require_subcommand(0, 1);
  campaign->add_option("plan", o->plan, "The plan file (JSON, docs/campaigns.md)");
  campaign->add_option("--out", o->dir, "The campaign's folder (created; a second run resumes)");
  campaign->add_option("--engine", o->engine, "local: this machine's cores; slurm: a job array")
      ->check(CLI::IsMember({"local", "slurm"}))
      ->capture_default_str();
  campaign->add_option("--jobs", o->jobs, "local: trials at once (default: the machine's cores)");
  campaign->add_option("--trials-per-chunk", o->trials_per_chunk,
                       "Trials per chunk store and Slurm task (default: the plan's, else 10)");
  campaign
      ->add_option("--sbatch-arg", o->sbatch_args,
                   "slurm: an argument for sbatch, e.g. --sbatch-arg=--partition=short (repeat)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  campaign->add_flag("--wait", o->wait, "slurm: wait for the tasks, then merge and report here");
  campaign->add_flag("--no-merge-job", o->no_merge_job,
                     "slurm: submit no job that merges the chunks after the array");
  campaign->add_flag("--dry-run", o->dry_run, "Check the plan and list its trials; run nothing");
  campaign->add_flag("--quiet", o->quiet, "No progress line");
  campaign->add_option("--by", o->by, "Report fields (as evbsort report --by)")
      ->capture_default_str();

  CLI::App* status = campaign->add_subcommand(
      "status", "Done, running, pending and failed chunks, from their stores and squeue/sacct");
  status->add_option("dir", o->dir, "The campaign's folder")->required();
  status->add_flag("--json", o->json, "Print it as JSON");
  status->callback([&action, o] {
    action = [o] { return printStatus(readCampaignManifest(o->dir), o->json); };
  });

  CLI::App* merge = campaign->add_subcommand(
      "merge", "Merge the chunk stores into DIR/all.db (afresh) and print the report");
  merge->add_option("dir", o->dir, "The campaign's folder")->required();
  merge->add_option("--by", o->by, "Report fields (as evbsort report --by)")->capture_default_str();
  merge->callback([&action, o] {
    action = [o] { return mergeAndReport(readCampaignManifest(o->dir), o->by); };
  });

  CLI::App* task = campaign->add_subcommand(
      "task", "Run one chunk's missing trials into DIR/chunk-K.db (what a Slurm task runs)");
  task->add_option("dir", o->dir, "The campaign's folder")->required();
  task->add_option("--chunk", o->chunk, "The chunk (the array task's index)")->required();
  task->add_option("--jobs", o->jobs, "Trials at once (default 1)");
  task->callback([&action, o] {
    action = [o]() -> int {
      const CampaignManifest manifest = readCampaignManifest(o->dir);
      if (o->chunk < 0 || o->chunk >= static_cast<int>(manifest.chunks.size())) {
        throw std::invalid_argument("--chunk " + std::to_string(o->chunk) +
                                    ": the campaign has chunks 0 to " +
                                    std::to_string(manifest.chunks.size() - 1));
      }
      const bool finished = runCampaignChunks(manifest, {o->chunk}, std::max(1, o->jobs), true);
      const ChunkProgress p = chunkProgress(manifest, o->chunk);
      std::printf("chunk %d: %d/%d trials ended in %s\n", o->chunk, p.ended, p.trials,
                  chunkStorePath(manifest.dir, o->chunk).c_str());
      return finished && p.done() ? 0 : 1;
    };
  });

  campaign->callback([&globals, &action, campaign, status, merge, task, o] {
    if (campaign->got_subcommand(status) || campaign->got_subcommand(merge) ||
        campaign->got_subcommand(task)) {
      return;
    }
    action = [&globals, o] { return runCampaign(*o, globals); };
  });
}

}  // namespace evb::server
