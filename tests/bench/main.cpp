// evbsort-bench: runs every module's benchmark suite and prints its figures.
// Usage: build/evbsort-bench [--quick] [--json] [--only SUITE...] [--root DIR] [--log-level L]
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/bench/bench.h"

#ifndef EVB_SOURCE_ROOT
#define EVB_SOURCE_ROOT "."
#endif

namespace {

bool selected(const std::vector<std::string>& only, const std::string& name) {
  return only.empty() || std::find(only.begin(), only.end(), name) != only.end();
}

int runSuites(const evb::bench::Options& bench_options, const std::vector<std::string>& only,
              bool json) {
  nlohmann::json figures_json = nlohmann::json::object();
  int failed_suites = 0;
  std::printf("%-36s %16s  %-10s %s\n", "figure", "value", "unit", "target");
  for (const evb::bench::Suite& suite : evb::bench::allSuites()) {
    if (!selected(only, suite.name)) continue;
    std::vector<evb::bench::Figure> figures;
    try {
      suite.run(bench_options, figures);
    } catch (const std::exception& error) {
      std::fprintf(stderr, "bench suite '%s' failed: %s\n", suite.name.c_str(), error.what());
      ++failed_suites;
    }
    for (const evb::bench::Figure& figure : figures) {
      std::printf("%-36s %16.6g  %-10s %s\n", figure.name.c_str(), figure.value,
                  figure.unit.c_str(), figure.target.c_str());
      std::fflush(stdout);
      figures_json[figure.name] = figure.value;
    }
  }
  if (evb::bench::allSuites().empty()) std::printf("(no benchmark suites are built yet)\n");
  if (json) std::cout << figures_json.dump() << std::endl;
  return failed_suites == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"evbsort-bench: measure every module of evbsort and print the figures."};
  evb::bench::Options bench_options;
  const char* env_root = std::getenv("EVBSORT_ROOT");
  bench_options.source_root = env_root != nullptr ? env_root : EVB_SOURCE_ROOT;
  std::string log_level = "warn";
  bool json = false;
  std::vector<std::string> only;
  app.add_option("--root", bench_options.source_root,
                 "Repository root holding assets/ (or EVBSORT_ROOT)")
      ->capture_default_str();
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off")
      ->capture_default_str();
  app.add_flag("--quick", bench_options.quick,
               "Fewer repetitions (a smoke check, noisier figures)");
  app.add_flag("--json", json,
               "Also print one JSON object {\"figure\": value, ...} on the last line");
  app.add_option("--only", only, "Run only these suites (bt, sim, ...)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error);
  }
  spdlog::set_level(spdlog::level::from_str(log_level));
  try {
    return runSuites(bench_options, only, json);
  } catch (const std::exception& error) {
    std::cerr << "evbsort-bench: " << error.what() << '\n';
    return 1;
  }
}
