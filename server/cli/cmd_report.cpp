// `evbsort report STORE [--by FIELDS] [--json] [--plot DIR]`: the paper-style results table over
// every ended trial of a results store (one `evbsort run`, or many merged by `runs merge`), per
// group of trials, with the success rate's 95% Wilson interval and the spread of the times.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "server/cli/commands.h"
#include "server/cli/svg_plots.h"
#include "server/store/results_store.h"
#include "server/store/trial_statistics.h"

namespace evb::server {
namespace {

void printGroup(const GroupStatistics& g) {
  std::printf("%s: %d trial(s)\n", groupLabel(g).c_str(), g.trials);
  std::printf("  %-16s %9s %8s %15s %10s %9s %10s\n", "class", "placed", "success", "95% interval",
              "time mean", "time std", "time median");
  auto row = [](const std::string& name, int placed, int total, const Interval& ci,
                const Spread& time) {
    const std::string fraction = std::to_string(placed) + "/" + std::to_string(total);
    std::printf("  %-16s %9s %7.1f%% %6.1f - %5.1f%% %9.1fs %8.1fs %9.1fs\n", name.c_str(),
                fraction.c_str(), total > 0 ? 100.0 * placed / total : 0.0, 100.0 * ci.low,
                100.0 * ci.high, time.mean, time.std, time.median);
  };
  for (const auto& [name, c] : g.classes) row(name, c.placed, c.total, c.success, c.time_s);
  row("total (trial)", g.placed, g.total, g.success, g.trial_time_s);
  std::printf(
      "  time per placed part: mean %.1f s, std %.1f s, median %.1f s; operator requests "
      "per trial: mean %.1f, median %.1f\n\n",
      g.part_time_s.mean, g.part_time_s.std, g.part_time_s.median, g.operator_requests.mean,
      g.operator_requests.median);
}

}  // namespace

int printStoreReport(const std::string& db, const std::string& by, bool as_json,
                     const std::string& plot_dir) {
  const ResultsStore store(db, StoreAccess::kReadOnly);
  std::vector<GroupStatistics> groups;
  try {
    groups = trialStatistics(store, splitGroupFields(by));
  } catch (const std::invalid_argument& e) {
    std::cerr << "evbsort report: --by: " << e.what() << '\n';
    return 1;
  }
  if (as_json) {
    std::cout << groupStatisticsJson(groups).dump(2) << '\n';
  } else {
    for (const GroupStatistics& g : groups) printGroup(g);
    if (groups.empty()) std::printf("(no ended trials in %s)\n", db.c_str());
  }
  std::fflush(stdout);
  if (!plot_dir.empty()) {
    for (const std::string& file : writeReportPlots(groups, plot_dir)) {
      std::fprintf(stderr, "wrote %s\n", file.c_str());
    }
  }
  return 0;
}

void addReportCommand(CLI::App& app, const GlobalOptions& /*globals*/, Action& action) {
  struct Options {
    std::string db;
    std::string by = "scenario,operator";
    bool json = false;
    std::string plot_dir;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand(
      "report", "Results table over every trial of a store, per group, with 95% intervals");
  command->add_option("store", options->db, "Results store (SQLite), e.g. one `runs merge` wrote")
      ->required()
      ->check(CLI::ExistingFile);
  command
      ->add_option("--by", options->by,
                   "Group trials by these fields, comma-separated (scenario, operator, tree, "
                   "faults, source, run; '' for one group)")
      ->capture_default_str();
  command->add_flag("--json", options->json, "Print the statistics as JSON");
  command->add_option("--plot", options->plot_dir,
                      "Write SVG plots (success by class, time per trial, time per class) here");
  command->callback([&action, options] {
    action = [options]() -> int {
      return printStoreReport(options->db, options->by, options->json, options->plot_dir);
    };
  });
}

}  // namespace evb::server
