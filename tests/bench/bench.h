// The figures that build/evbsort-bench prints: every module adds a suite that measures its own.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace evb::bench {

/// One measured figure, e.g. {"bt_ticks_per_s", 2.4e7, "ticks/s", ">= 2e7"}.
struct Figure {
  std::string name;
  double value = 0.0;
  std::string unit;
  std::string target;  // the figure aimed at, e.g. ">= 2e7"; empty when only reported
};

struct Options {
  bool quick = false;           // fewer repetitions, for a smoke check
  std::string source_root;      // repository root (assets/), for suites that load scenarios
};

/// A suite measures and appends its figures; it throws on a setup error (missing asset, ...).
struct Suite {
  std::string name;  // "bt", "sim", ...
  std::function<void(const Options&, std::vector<Figure>&)> run;
};

/// Every suite of the project, in a stable order.
const std::vector<Suite>& allSuites();

}  // namespace evb::bench
