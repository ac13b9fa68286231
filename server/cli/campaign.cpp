// A campaign's folder, its local engine (the trial pool) and its Slurm engine (campaign.h).
#include "server/cli/campaign.h"

#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "server/cli/trial_pool.h"
#include "server/mission/operator_mode.h"
#include "server/store/store_merge.h"

namespace evb::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kManifestFormat = 1;
constexpr int kAllRuns = 1 << 30;
// Chunks whose stores one pool writes at once: each open store holds three files (the database,
// its WAL and its index), and a campaign of thousands of chunks would run out of descriptors.
constexpr std::size_t kChunksPerPool = 64;

std::string nowIso() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

json trialJson(const CampaignTrial& t) {
  return {{"scenario", t.scenario},
          {"scenario_path", t.scenario_path},
          {"operator", t.operator_mode},
          {"operator_faults", t.operator_faults},
          {"tree", t.tree},
          {"tree_file", t.tree_file},
          {"seed", t.seed}};
}

CampaignTrial trialFrom(const json& j) {
  CampaignTrial t;
  t.scenario = j.at("scenario").get<std::string>();
  t.scenario_path = j.at("scenario_path").get<std::string>();
  t.operator_mode = j.at("operator").get<std::string>();
  t.operator_faults = j.at("operator_faults").get<double>();
  t.tree = j.at("tree").get<std::string>();
  t.tree_file = j.at("tree_file").get<std::string>();
  t.seed = j.at("seed").get<std::uint64_t>();
  return t;
}

std::string manifestPath(const std::string& dir) {
  return (fs::path(dir) / "campaign.json").string();
}

// The trial a stored one is, by the key merges use.
std::uint64_t storedSeed(const StoredRun& run, const StoredTrial& trial) {
  const std::size_t index = trial.trial > 0 ? static_cast<std::size_t>(trial.trial - 1) : 0;
  if (trial.seed == 0 && index < run.record.seeds.size()) return run.record.seeds[index];
  return trial.seed;
}

std::string keyOf(const CampaignTrial& trial) { return trialKey(trial.record(), trial.seed); }

// The keys of the trials ended in a store, and how many were begun but not ended.
std::set<std::string> endedKeys(const ResultsStore& store, int* cut_short) {
  std::set<std::string> keys;
  for (const StoredRun& run : store.listRuns(kAllRuns)) {
    std::set<int> numbers;
    for (const StoredTrial& trial : store.trials(run.id)) {
      keys.insert(trialKey(run.record, storedSeed(run, trial)));
      numbers.insert(trial.trial);
    }
    if (cut_short != nullptr && run.status != "finished") {
      std::set<int> begun;
      for (const StoredPart& part : store.parts(run.id)) {
        if (!numbers.contains(part.trial)) begun.insert(part.trial);
      }
      *cut_short += static_cast<int>(begun.size());
    }
  }
  return keys;
}

std::string shellQuote(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

std::string trimmed(std::string text) {
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
  std::size_t start = 0;
  while (start < text.size() && std::isspace(static_cast<unsigned char>(text[start]))) ++start;
  return text.substr(start);
}

std::string slurmName(const CampaignManifest& manifest) {
  std::string name =
      manifest.name.empty() ? fs::path(manifest.dir).filename().string() : manifest.name;
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '_';
  }
  return "evbsort-" + name;
}

// "123_4" -> (123, 4); "123_[2-3,5%2]" -> (123, 2), (123, 3), (123, 5).
std::vector<std::pair<std::string, int>> arrayElements(const std::string& id) {
  std::vector<std::pair<std::string, int>> out;
  const std::size_t underscore = id.find('_');
  if (underscore == std::string::npos) return out;
  const std::string job = id.substr(0, underscore);
  std::string rest = id.substr(underscore + 1);
  if (!rest.empty() && rest.front() == '[') {
    rest = rest.substr(
        1, rest.find(']') == std::string::npos ? std::string::npos : rest.find(']') - 1);
    rest = rest.substr(0, rest.find('%'));
    std::stringstream parts(rest);
    for (std::string part; std::getline(parts, part, ',');) {
      const std::size_t dash = part.find('-');
      try {
        const int first = std::stoi(part.substr(0, dash));
        const int last = dash == std::string::npos ? first : std::stoi(part.substr(dash + 1));
        for (int i = first; i <= last && i - first < 1000000; ++i) out.emplace_back(job, i);
      } catch (const std::exception&) {
      }
    }
    return out;
  }
  try {
    out.emplace_back(job, std::stoi(rest));
  } catch (const std::exception&) {
  }
  return out;
}

}  // namespace

int CampaignManifest::trialCount() const {
  int n = 0;
  for (const auto& chunk : chunks) n += static_cast<int>(chunk.size());
  return n;
}

const CampaignSubmission* CampaignManifest::lastSubmission(int chunk) const {
  for (auto s = submissions.rbegin(); s != submissions.rend(); ++s) {
    if (std::find(s->chunks.begin(), s->chunks.end(), chunk) != s->chunks.end()) return &*s;
  }
  return nullptr;
}

std::string chunkStorePath(const std::string& dir, int chunk) {
  return (fs::path(dir) / ("chunk-" + std::to_string(chunk) + ".db")).string();
}

std::string mergedStorePath(const std::string& dir) { return (fs::path(dir) / "all.db").string(); }

void writeCampaignManifest(const CampaignManifest& manifest) {
  json chunks = json::array();
  for (const auto& chunk : manifest.chunks) {
    json trials = json::array();
    for (const CampaignTrial& t : chunk) trials.push_back(trialJson(t));
    chunks.push_back(trials);
  }
  json submissions = json::array();
  for (const CampaignSubmission& s : manifest.submissions) {
    submissions.push_back({{"engine", s.engine},
                           {"job_id", s.job_id},
                           {"merge_job_id", s.merge_job_id},
                           {"chunks", s.chunks},
                           {"at", s.at}});
  }
  const json doc = {{"format", kManifestFormat},
                    {"plan", manifest.plan_path},
                    {"name", manifest.name},
                    {"source_root", manifest.source_root},
                    {"evbsort", manifest.evbsort},
                    {"slurm",
                     {{"cpus_per_task", manifest.slurm.cpus_per_task},
                      {"time", manifest.slurm.time_limit},
                      {"sbatch_args", manifest.slurm.sbatch_args}}},
                    {"chunks", chunks},
                    {"submissions", submissions}};
  const std::string path = manifestPath(manifest.dir);
  const std::string temporary = path + ".partial";
  {
    std::ofstream out(temporary);
    out << doc.dump(1) << '\n';
    if (!out) throw CampaignError("cannot write " + temporary);
  }
  std::error_code error;
  fs::rename(temporary, path, error);
  if (error) throw CampaignError("cannot write " + path + ": " + error.message());
}

CampaignManifest readCampaignManifest(const std::string& dir_in) {
  const std::string dir = fs::absolute(fs::path(dir_in)).lexically_normal().string();
  const std::string path = manifestPath(dir);
  std::ifstream in(path);
  if (!in) throw CampaignError("no campaign in " + dir + " (no campaign.json)");
  CampaignManifest manifest;
  manifest.dir = dir;
  try {
    const json doc = json::parse(in);
    if (doc.value("format", 0) != kManifestFormat) {
      throw CampaignError(path + ": format " + std::to_string(doc.value("format", 0)) +
                          ", this build reads format " + std::to_string(kManifestFormat));
    }
    manifest.plan_path = doc.at("plan").get<std::string>();
    manifest.name = doc.value("name", "");
    manifest.source_root = doc.at("source_root").get<std::string>();
    manifest.evbsort = doc.value("evbsort", "");
    const json slurm = doc.value("slurm", json::object());
    manifest.slurm.cpus_per_task = slurm.value("cpus_per_task", 1);
    manifest.slurm.time_limit = slurm.value("time", "");
    manifest.slurm.sbatch_args = slurm.value("sbatch_args", std::vector<std::string>{});
    for (const json& chunk : doc.at("chunks")) {
      std::vector<CampaignTrial> trials;
      for (const json& t : chunk) trials.push_back(trialFrom(t));
      manifest.chunks.push_back(std::move(trials));
    }
    for (const json& s : doc.value("submissions", json::array())) {
      manifest.submissions.push_back({s.value("engine", ""), s.value("job_id", ""),
                                      s.value("merge_job_id", ""),
                                      s.value("chunks", std::vector<int>{}), s.value("at", "")});
    }
  } catch (const json::exception& error) {
    throw CampaignError(path + ": not a campaign manifest: " + error.what());
  }
  return manifest;
}

CampaignManifest prepareCampaignFolder(const CampaignPlan& plan, const std::string& dir_in,
                                       const std::string& source_root, const std::string& evbsort) {
  const std::string dir = fs::absolute(fs::path(dir_in)).lexically_normal().string();
  CampaignManifest manifest;
  manifest.dir = dir;
  manifest.plan_path = fs::absolute(fs::path(plan.path)).lexically_normal().string();
  manifest.name = plan.name;
  manifest.source_root = fs::absolute(fs::path(source_root)).lexically_normal().string();
  manifest.evbsort = evbsort;
  manifest.slurm = plan.slurm;
  for (int k = 0; k < plan.chunkCount(); ++k) manifest.chunks.push_back(plan.chunk(k));
  if (fs::exists(manifestPath(dir))) {
    const CampaignManifest existing = readCampaignManifest(dir);
    if (existing.chunks != manifest.chunks) {
      std::string detail = std::to_string(existing.trialCount()) + " trials in " +
                           std::to_string(existing.chunks.size()) + " chunks there, " +
                           std::to_string(manifest.trialCount()) + " in " +
                           std::to_string(manifest.chunks.size()) + " from this plan";
      for (std::size_t k = 0; k < std::min(existing.chunks.size(), manifest.chunks.size()); ++k) {
        if (existing.chunks[k] != manifest.chunks[k]) {
          detail += "; chunk " + std::to_string(k) + " differs first";
          break;
        }
      }
      throw CampaignError(dir + " holds another campaign (" + existing.plan_path + ": " + detail +
                          "): give another --out, or remove the folder to start over");
    }
    manifest.submissions = existing.submissions;
  } else {
    std::error_code error;
    fs::create_directories(dir, error);
    if (error) throw CampaignError("cannot create " + dir + ": " + error.message());
  }
  writeCampaignManifest(manifest);
  return manifest;
}

ChunkProgress chunkProgress(const CampaignManifest& manifest, int chunk) {
  ChunkProgress progress;
  progress.chunk = chunk;
  const std::vector<CampaignTrial>& trials = manifest.chunks.at(static_cast<std::size_t>(chunk));
  progress.trials = static_cast<int>(trials.size());
  const std::string path = chunkStorePath(manifest.dir, chunk);
  if (!fs::exists(path)) return progress;
  progress.store_exists = true;
  try {
    const ResultsStore store(path, StoreAccess::kReadOnly);
    const std::set<std::string> ended = endedKeys(store, &progress.cut_short);
    for (const CampaignTrial& trial : trials)
      progress.ended += ended.contains(keyOf(trial)) ? 1 : 0;
  } catch (const StoreError& error) {
    throw CampaignError("chunk " + std::to_string(chunk) + ": " + error.what());
  }
  return progress;
}

bool runCampaignChunks(const CampaignManifest& manifest, const std::vector<int>& chunks, int jobs,
                       bool quiet) {
  bool all_finished = true;
  for (std::size_t from = 0; from < chunks.size(); from += kChunksPerPool) {
    std::vector<std::unique_ptr<ResultsStore>> stores;
    std::vector<PoolRun> runs;
    for (std::size_t i = from; i < std::min(chunks.size(), from + kChunksPerPool); ++i) {
      const int k = chunks[i];
      auto store = std::make_unique<ResultsStore>(chunkStorePath(manifest.dir, k));
      const std::set<std::string> ended = endedKeys(*store, nullptr);
      for (const CampaignTrial& trial : manifest.chunks.at(static_cast<std::size_t>(k))) {
        if (ended.contains(keyOf(trial))) continue;
        const RunRecord record = trial.record();
        // Consecutive trials of one scenario, tree and operator are one run of the store.
        if (runs.empty() || runs.back().store != store.get() ||
            trialKey(runs.back().record, 0) != trialKey(record, 0)) {
          PoolRun run;
          run.store = store.get();
          run.record = record;
          run.label = "chunk " + std::to_string(k) + ": " + trial.scenario + ", " +
                      trial.operator_mode + (trial.tree.empty() ? "" : ", tree " + trial.tree);
          if (trial.operator_faults > 0.0) {
            char faults[48];
            std::snprintf(faults, sizeof(faults), ", faults %g", trial.operator_faults);
            run.label += faults;
          }
          runs.push_back(std::move(run));
        }
        RunConfig config;
        config.scenario = trial.scenario_path;
        config.seed = trial.seed;
        const auto mode = mission::parseOperatorMode(trial.operator_mode);
        if (!mode)
          throw CampaignError("campaign.json names an unknown operator " + trial.operator_mode);
        config.operator_mode = *mode;
        config.operator_fault_probability = trial.operator_faults;
        config.source_root = manifest.source_root;
        config.tree_file = trial.tree_file;
        runs.back().trials.push_back(config);
      }
      stores.push_back(std::move(store));
    }
    if (runs.empty()) continue;
    PoolOptions options;
    options.jobs = jobs;
    options.quiet = quiet;
    for (const PoolRunOutcome& outcome : runTrialPool(runs, options)) {
      all_finished = all_finished && outcome.status == "finished";
    }
  }
  return all_finished;
}

CampaignMerge mergeCampaign(const CampaignManifest& manifest) {
  CampaignMerge merge;
  const std::string target_path = mergedStorePath(manifest.dir);
  const std::string partial = target_path + ".partial";
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(partial + suffix);
  {
    ResultsStore target(partial, StoreAccess::kScratch);
    for (int k = 0; k < static_cast<int>(manifest.chunks.size()); ++k) {
      const std::string path = chunkStorePath(manifest.dir, k);
      if (!fs::exists(path)) continue;
      try {
        const ResultsStore source(path, StoreAccess::kReadOnly);
        const MergeOutcome outcome = mergeStore(target, source, path);
        merge.trials += outcome.trials_added;
        merge.cut_short += outcome.unfinished_skipped;
        for (const std::string& problem : outcome.disagreements) merge.problems.push_back(problem);
        ++merge.chunks_merged;
      } catch (const StoreError& error) {
        merge.problems.push_back(error.what());
      }
    }
  }
  // The store is closed (its WAL folded in): the rename makes the whole of it appear at once.
  for (const char* suffix : {"-wal", "-shm"}) fs::remove(target_path + suffix);
  fs::rename(partial, target_path);
  return merge;
}

// ------------------------------------------------------------------------------------ Slurm

int runProgram(const std::vector<std::string>& argv, std::string* out, std::string* err) {
  int out_pipe[2], err_pipe[2];
  if (pipe(out_pipe) != 0) return 127;
  if (pipe(err_pipe) != 0) {
    close(out_pipe[0]);
    close(out_pipe[1]);
    return 127;
  }
  const pid_t pid = fork();
  if (pid < 0) return 127;
  if (pid == 0) {
    dup2(out_pipe[1], STDOUT_FILENO);
    dup2(err_pipe[1], STDERR_FILENO);
    close(out_pipe[0]);
    close(err_pipe[0]);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execvp(args[0], args.data());
    _exit(127);
  }
  close(out_pipe[1]);
  close(err_pipe[1]);
  // Both pipes at once, so that a chatty stderr cannot block the child on a full pipe.
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  std::string* sinks[2] = {out, err};
  int open_fds = 2;
  char buffer[4096];
  while (open_fds > 0) {
    if (poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
      const ssize_t n = read(fds[i].fd, buffer, sizeof(buffer));
      if (n > 0) {
        if (sinks[i] != nullptr) sinks[i]->append(buffer, static_cast<std::size_t>(n));
      } else {
        close(fds[i].fd);
        fds[i].fd = -1;
        --open_fds;
      }
    }
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status)
                           : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

bool onPath(const std::string& program) {
  if (program.find('/') != std::string::npos) return access(program.c_str(), X_OK) == 0;
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr ? path : "/usr/bin:/bin");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    if (!dir.empty() && access((fs::path(dir) / program).c_str(), X_OK) == 0) return true;
  }
  return false;
}

bool slurmStateActive(const std::string& state) {
  static const std::set<std::string> kActive = {
      "PENDING",     "RUNNING",  "CONFIGURING", "COMPLETING", "REQUEUED",  "REQUEUE_HOLD",
      "REQUEUE_FED", "RESIZING", "SUSPENDED",   "STOPPED",    "SIGNALING", "STAGE_OUT"};
  return kActive.contains(state);
}

SlurmStates querySlurm(const CampaignManifest& manifest) {
  SlurmStates states;
  std::set<std::string> jobs;
  for (const CampaignSubmission& s : manifest.submissions) {
    if (s.engine == "slurm" && !s.job_id.empty()) jobs.insert(s.job_id);
  }
  if (jobs.empty()) return states;
  // An element's state counts only for the chunk's latest submission.
  auto record = [&](const std::string& id, const std::string& state_text) {
    std::string state = state_text.substr(0, state_text.find(' '));  // "CANCELLED by 0"
    for (const auto& [job, index] : arrayElements(id)) {
      if (index < 0 || index >= static_cast<int>(manifest.chunks.size())) continue;
      const CampaignSubmission* last = manifest.lastSubmission(index);
      if (last != nullptr && last->job_id == job) states.by_chunk[index] = state;
    }
  };
  std::string list;
  for (const std::string& job : jobs) list += (list.empty() ? "" : ",") + job;
  // sacct knows jobs that have left the queue (when the cluster keeps accounting); squeue knows
  // the queue now and recently ended jobs, and overrides.
  if (onPath("sacct")) {
    std::string out;
    if (runProgram({"sacct", "-n", "-P", "-X", "-j", list, "-o", "JobID,State"}, &out) == 0) {
      states.available = true;
      states.source = "sacct";
      std::stringstream lines(out);
      for (std::string line; std::getline(lines, line);) {
        const std::size_t bar = line.find('|');
        if (bar != std::string::npos) record(line.substr(0, bar), trimmed(line.substr(bar + 1)));
      }
    }
  }
  if (onPath("squeue")) {
    std::string out;
    if (runProgram({"squeue", "-h", "-r", "--me", "--states=all", "-o", "%i|%T"}, &out) == 0) {
      states.source = states.available ? "squeue+sacct" : "squeue";
      states.available = true;
      std::stringstream lines(out);
      for (std::string line; std::getline(lines, line);) {
        const std::size_t bar = line.find('|');
        if (bar == std::string::npos) continue;
        const std::string id = trimmed(line.substr(0, bar));
        if (jobs.contains(id.substr(0, id.find('_')))) record(id, trimmed(line.substr(bar + 1)));
      }
    }
  }
  return states;
}

std::string arraySpec(const std::vector<int>& chunks_in) {
  std::vector<int> chunks = chunks_in;
  std::sort(chunks.begin(), chunks.end());
  std::string spec;
  for (std::size_t i = 0; i < chunks.size();) {
    std::size_t j = i;
    while (j + 1 < chunks.size() && chunks[j + 1] == chunks[j] + 1) ++j;
    spec += (spec.empty() ? "" : ",") + std::to_string(chunks[i]);
    if (j > i) spec += "-" + std::to_string(chunks[j]);
    i = j + 1;
  }
  return spec;
}

CampaignSubmission submitSlurm(CampaignManifest& manifest, const std::vector<int>& chunks,
                               const SlurmSubmitOptions& options) {
  if (!onPath("sbatch")) {
    throw CampaignError(
        "sbatch is not on PATH: --engine slurm submits through a Slurm client (Debian: "
        "slurm-client or slurm-wlm; scripts/setup installs it)");
  }
  const fs::path dir(manifest.dir);
  std::error_code error;
  fs::create_directories(dir / "logs", error);
  if (error)
    throw CampaignError("cannot create " + (dir / "logs").string() + ": " + error.message());
  // The script every task runs: its chunk is its array index; its threads, the CPUs Slurm gave.
  const std::string script = (dir / "campaign.sbatch").string();
  {
    std::ofstream out(script);
    out << "#!/bin/sh\n"
        << "# One task of an evbsort campaign: the trials of chunk $SLURM_ARRAY_TASK_ID of\n"
        << "# campaign.json beside this file, into chunk-$SLURM_ARRAY_TASK_ID.db (written by\n"
        << "# `evbsort campaign`, submitted with sbatch --array).\n"
        << "exec " << shellQuote(manifest.evbsort) << " --root " << shellQuote(manifest.source_root)
        << " campaign task " << shellQuote(manifest.dir)
        << " --chunk \"$SLURM_ARRAY_TASK_ID\" --jobs \"${SLURM_CPUS_PER_TASK:-1}\"\n";
    if (!out) throw CampaignError("cannot write " + script);
  }
  fs::permissions(script, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                              fs::perms::others_read | fs::perms::others_exec);

  std::vector<std::string> common = {"--job-name=" + slurmName(manifest),
                                     "--chdir=" + manifest.dir};
  if (!options.plan.time_limit.empty()) common.push_back("--time=" + options.plan.time_limit);
  for (const std::string& a : options.plan.sbatch_args) common.push_back(a);
  for (const std::string& a : options.extra_sbatch_args) common.push_back(a);

  auto sbatch = [&](std::vector<std::string> args, const std::string& what) {
    std::vector<std::string> argv = {"sbatch", "--parsable"};
    argv.insert(argv.end(), common.begin(), common.end());
    argv.insert(argv.end(), args.begin(), args.end());
    std::string out, err;
    const int code = runProgram(argv, &out, &err);
    if (code != 0) {
      std::string command;
      for (const std::string& a : argv) command += (command.empty() ? "" : " ") + a;
      throw CampaignError("sbatch failed for the " + what + " (exit " + std::to_string(code) +
                          "): " + trimmed(err.empty() ? out : err) + "\n  command: " + command);
    }
    // --parsable prints "JOBID" or "JOBID;CLUSTER".
    const std::string id = trimmed(out.substr(0, out.find(';')));
    if (id.empty() ||
        !std::all_of(id.begin(), id.end(), [](unsigned char c) { return std::isdigit(c); })) {
      throw CampaignError("sbatch printed no job id for the " + what + ": '" + trimmed(out) + "'");
    }
    return id;
  };

  CampaignSubmission submission;
  submission.engine = "slurm";
  submission.chunks = chunks;
  submission.at = nowIso();
  submission.job_id =
      sbatch({"--array=" + arraySpec(chunks),
              "--cpus-per-task=" + std::to_string(std::max(1, options.plan.cpus_per_task)),
              "--output=" + (dir / "logs" / "chunk-%a.log").string(), script},
             "job array");
  manifest.submissions.push_back(submission);
  writeCampaignManifest(manifest);
  if (options.merge_job) {
    // After every task, whatever became of it: the merge takes what is there, status says the
    // rest.
    const std::string command = shellQuote(manifest.evbsort) + " --root " +
                                shellQuote(manifest.source_root) + " campaign merge " +
                                shellQuote(manifest.dir);
    try {
      manifest.submissions.back().merge_job_id =
          sbatch({"--dependency=afterany:" + submission.job_id,
                  "--output=" + (dir / "logs" / "merge.log").string(), "--wrap=" + command},
                 "merge job");
      writeCampaignManifest(manifest);
    } catch (const CampaignError& e) {
      std::fprintf(stderr, "evbsort campaign: the array is submitted, the merge job is not: %s\n",
                   e.what());
    }
  }
  return manifest.submissions.back();
}

}  // namespace evb::server
