// `evbsort bench`: runs every module's benchmark suite and prints its figures.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>

#include "server/commands.h"
#include "tests/bench/bench.h"

namespace evb::server {

void addBenchCommand(CLI::App& app, const GlobalOptions& globals, Action& action) {
  struct Options {
    bool quick = false;
    bool json = false;
    std::vector<std::string> only;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand("bench", "Measure every module and print the figures");
  command->add_flag("--quick", options->quick, "Fewer repetitions (a smoke check, noisier figures)");
  command->add_flag("--json", options->json,
                    "Also print one JSON object {\"figure\": value, ...} on the last line");
  command->add_option("--only", options->only, "Run only these suites (bt, sim, ...)");
  command->callback([&globals, &action, options] {
    action = [&globals, options]() -> int {
      bench::Options bench_options;
      bench_options.quick = options->quick;
      bench_options.source_root = globals.source_root;
      nlohmann::json figures_json = nlohmann::json::object();
      int failed_suites = 0;
      std::printf("%-36s %16s  %-10s %s\n", "figure", "value", "unit", "target");
      for (const bench::Suite& suite : bench::allSuites()) {
        if (!options->only.empty() &&
            std::find(options->only.begin(), options->only.end(), suite.name) ==
                options->only.end()) {
          continue;
        }
        std::vector<bench::Figure> figures;
        try {
          suite.run(bench_options, figures);
        } catch (const std::exception& error) {
          std::fprintf(stderr, "bench suite '%s' failed: %s\n", suite.name.c_str(), error.what());
          ++failed_suites;
        }
        for (const bench::Figure& figure : figures) {
          std::printf("%-36s %16.6g  %-10s %s\n", figure.name.c_str(), figure.value,
                      figure.unit.c_str(), figure.target.c_str());
          std::fflush(stdout);
          figures_json[figure.name] = figure.value;
        }
      }
      if (bench::allSuites().empty()) std::printf("(no benchmark suites are built yet)\n");
      if (options->json) std::cout << figures_json.dump() << std::endl;
      return failed_suites == 0 ? 0 : 1;
    };
  });
}

}  // namespace evb::server
