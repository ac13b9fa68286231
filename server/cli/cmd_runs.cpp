// `evbsort runs list`, `evbsort runs show ID` and `evbsort runs export ID`: read past runs back
// from the results store.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "server/cli/bt_log_export.h"
#include "server/cli/commands.h"
#include "server/store/groot_log.h"
#include "server/store/results_store.h"
#include "server/store/store_merge.h"

namespace evb::server {
namespace {

using nlohmann::json;

std::string seedsText(const std::vector<std::uint64_t>& seeds) {
  if (seeds.empty()) return "-";
  if (seeds.size() == 1) return std::to_string(seeds.front());
  return std::to_string(seeds.front()) + ".." + std::to_string(seeds.back());
}

// The results table in the form of the paper's Tables 1 and 2.
void printResults(const json& report) {
  const json summary = report.value("summary", json::object());
  std::printf("%-16s %8s %9s %14s %12s\n", "class", "placed", "success", "time mean (s)",
              "time std (s)");
  const json classes = summary.value("classes", json::object());
  for (const auto& [name, c] : classes.items()) {
    const int placed = c.value("placed", 0);
    const int total = c.value("total", 0);
    std::printf("%-16s %4d/%-3d %8.1f%% %14.1f %12.1f\n", name.c_str(), placed, total,
                total > 0 ? 100.0 * placed / total : 0.0, c.value("time_s_mean", 0.0),
                c.value("time_s_std", 0.0));
  }
  const int placed = summary.value("placed", 0);
  const int total = summary.value("total", 0);
  std::printf("%-16s %4d/%-3d %8.1f%% %14.1f   (mean sim time per trial)\n", "total", placed, total,
              total > 0 ? 100.0 * placed / total : 0.0, summary.value("sim_time_s_mean", 0.0));
}

}  // namespace

void addRunsCommand(CLI::App& app, const GlobalOptions& globals, Action& action) {
  struct Options {
    std::string db = "evbsort.db";
    std::string id;
    bool json = false;
    int limit = 50;
    std::string format;
    std::string out;
    int trial = 0;  // 0: the first trial with tree events
  };
  auto options = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand("runs", "List or show past runs from the results store");
  command->require_subcommand(1);
  command->add_option("--db", options->db, "SQLite results store")->capture_default_str();
  CLI::App* list = command->add_subcommand("list", "List past runs, newest first");
  list->add_option("--limit", options->limit, "At most this many")->capture_default_str();
  list->add_option("--db", options->db, "SQLite results store");
  CLI::App* show = command->add_subcommand("show", "Show one run: results table and parts");
  show->add_option("id", options->id, "Run id")->required();
  show->add_flag("--json", options->json, "Print the report JSON instead");
  show->add_option("--db", options->db, "SQLite results store");

  CLI::App* exporter = command->add_subcommand(
      "export", "Write a run's tree transitions as a BehaviorTree.CPP log for Groot2");
  exporter->add_option("id", options->id, "Run id")->required();
  exporter->add_option("--format", options->format, "btlog (FileLogger2) or db3 (SqliteLogger)")
      ->check(CLI::IsMember({"btlog", "db3"}));
  exporter->add_option("--out", options->out, "Output file (.btlog or .db3, as Groot2 expects)")
      ->required();
  exporter->add_option("--trial", options->trial, "Trial (default: the first with tree events)");
  exporter->add_option("--db", options->db, "SQLite results store");
  auto sources = std::make_shared<std::vector<std::string>>();
  CLI::App* merge = command->add_subcommand(
      "merge", "Add the trials of other results stores to --db (each trial once)");
  merge->add_option("stores", *sources, "Results stores to read (SQLite files)")
      ->required()
      ->check(CLI::ExistingFile);
  merge->add_option("--db", options->db, "The store to add them to (created if needed)")
      ->required();
  merge->callback([&action, options, sources] {
    action = [options, sources]() -> int {
      int disagreements = 0;
      try {
        mergeStoreFiles(options->db, *sources,
                        [&](const std::string& path, const MergeOutcome& outcome) {
                          std::printf(
                              "%s: %d trials added in %d runs, %d already there, %d cut short "
                              "left out\n",
                              path.c_str(), outcome.trials_added, outcome.runs_added,
                              outcome.duplicates_skipped, outcome.unfinished_skipped);
                          for (const std::string& problem : outcome.disagreements) {
                            std::fprintf(stderr, "evbsort runs merge: %s\n", problem.c_str());
                          }
                          disagreements += static_cast<int>(outcome.disagreements.size());
                        });
      } catch (const StoreError& error) {
        std::cerr << "evbsort runs merge: " << error.what() << '\n';
        return 1;
      }
      if (disagreements > 0) {
        std::fprintf(stderr,
                     "evbsort runs merge: %d trial(s) disagree with a record of the same trial and "
                     "were left out (different builds or inputs?)\n",
                     disagreements);
        return 1;
      }
      return 0;
    };
  });

  auto open = [options]() {
    if (!std::filesystem::exists(options->db)) {
      throw std::runtime_error("no results store at " + options->db + " (use --db)");
    }
    return std::make_unique<ResultsStore>(options->db);
  };
  list->callback([&action, options, open] {
    action = [options, open]() -> int {
      auto store = open();
      const std::vector<StoredRun> runs = store->listRuns(options->limit);
      std::printf("%-5s %-12s %-9s %-6s %-11s %6s %-9s %14s  %s\n", "id", "scenario", "seeds", "op",
                  "status", "trials", "placed", "sim time/trial", "created");
      for (const StoredRun& run : runs) {
        // Totals over every part recorded (ended trials and an interrupted one, as `runs show`
        // counts them); a run with no part recorded yet shows its current progress.
        const bool recorded = run.trials_total > 0;
        const int placed = recorded ? run.trials_placed : run.parts_placed;
        const int total = recorded ? run.trials_total : run.parts_total;
        const double sim_s = run.trials > 0 ? run.trials_sim_time_s_mean : run.sim_time_s;
        const std::string fraction = std::to_string(placed) + "/" + std::to_string(total);
        std::printf("%-5s %-12s %-9s %-6s %-11s %6d %-9s %13.1fs  %s\n", run.id.c_str(),
                    run.record.scenario.c_str(), seedsText(run.record.seeds).c_str(),
                    run.record.operator_mode.c_str(), run.status.c_str(), run.trials,
                    fraction.c_str(), sim_s, run.created_at.c_str());
      }
      if (runs.empty()) std::printf("(no runs in %s)\n", options->db.c_str());
      return 0;
    };
  });
  show->callback([&action, options, open] {
    action = [options, open]() -> int {
      auto store = open();
      const std::optional<StoredRun> run = store->run(options->id);
      if (!run) {
        std::cerr << "evbsort runs show: no run '" << options->id << "' in " << options->db << '\n';
        return 1;
      }
      const json report = json::parse(store->runReport(options->id).value_or("{}"));
      if (options->json) {
        std::cout << report.dump(2) << std::endl;
        return 0;
      }
      std::printf("run %s: scenario %s, seeds %s, operator %s, %s (%s .. %s)\n", run->id.c_str(),
                  run->record.scenario.c_str(), seedsText(run->record.seeds).c_str(),
                  run->record.operator_mode.c_str(), run->status.c_str(), run->created_at.c_str(),
                  run->finished_at.empty() ? "-" : run->finished_at.c_str());
      if (!run->failure.empty()) std::printf("failure: %s\n", run->failure.c_str());
      std::printf("sim time %.1f s, wall time %.1f s, %d trial(s), %lld events\n\n",
                  run->sim_time_s, run->wall_time_s, run->trials,
                  static_cast<long long>(store->eventCount(run->id)));
      printResults(report);
      const std::vector<StoredPart> parts = store->parts(run->id);
      if (!parts.empty()) {
        std::printf("\n%-5s %-22s %-16s %-14s %8s %9s  %s\n", "trial", "part", "class", "outcome",
                    "attempts", "time (s)", "why it failed (after attempt)");
        for (const StoredPart& part : parts) {
          const std::string why =
              part.failure_reason.empty()
                  ? std::string()
                  : part.failure_reason + " (" + std::to_string(part.failure_attempt) + ")";
          std::printf("%-5d %-22s %-16s %-14s %8d %9.1f  %s\n", part.trial, part.part_id.c_str(),
                      part.part_class.c_str(), part.outcome.c_str(), part.attempts, part.time_s,
                      why.c_str());
        }
      }
      return 0;
    };
  });
  exporter->callback([&action, &globals, options, open] {
    action = [options, open, root = globals.source_root]() -> int {
      // Groot2 tells the two formats apart by the file's extension, so it decides the format
      // when --format is not given and must agree with it when it is.
      const std::string extension = std::filesystem::path(options->out).extension().string();
      const std::string format =
          options->format.empty() ? extension.substr(extension.empty() ? 0 : 1) : options->format;
      if (format != "btlog" && format != "db3") {
        std::cerr << "evbsort runs export: --out " << options->out
                  << ": give --format btlog or db3 (or a .btlog or .db3 file)\n";
        return 1;
      }
      if (extension != "." + format) {
        std::cerr << "evbsort runs export: --out " << options->out << ": Groot2 opens a " << format
                  << " log only as a ." << format << " file\n";
        return 1;
      }
      try {
        auto store = open();
        const std::optional<int> trial =
            options->trial > 0 ? std::optional<int>(options->trial) : std::nullopt;
        const GrootLog log = recordedGrootLog(*store, options->id, trial, root);
        if (format == "btlog") {
          writeBtlog(log, options->out);
        } else {
          writeDb3(log, options->out);
        }
        std::printf("%s: %zu transitions of %zu nodes (run %s)\n", options->out.c_str(),
                    log.transitions.size(), log.nodes.size(), options->id.c_str());
      } catch (const std::exception& e) {
        std::cerr << "evbsort runs export: " << e.what() << '\n';
        return 1;
      }
      return 0;
    };
  });
}

}  // namespace evb::server
