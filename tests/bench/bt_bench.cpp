// Behaviour-tree engine figures: node ticks per second on the 1,000-node tree of built-in nodes
// (assets/trees/examples/bench_1000.xml), every node visited by each root tick.
#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

#include "bt/factory.h"
#include "bt/tree.h"
#include "tests/bench/suites.h"

namespace evb::bench {

void runBtBench(const Options& options, std::vector<Figure>& figures) {
  const std::string path = options.source_root + "/assets/trees/examples/bench_1000.xml";
  bt::Factory factory;
  bt::Tree tree = factory.createTreeFromFile(path);
  const std::uint64_t start_count = tree.context()->tick_count;
  tree.tickExactlyOnce();
  const std::uint64_t per_root_tick = tree.context()->tick_count - start_count;
  if (per_root_tick != tree.nodes().size()) {
    throw std::runtime_error("bt bench: a root tick visited " + std::to_string(per_root_tick) +
                             " of " + std::to_string(tree.nodes().size()) + " nodes");
  }
  using Clock = std::chrono::steady_clock;
  const double run_s = options.quick ? 0.05 : 0.3;
  const int repetitions = options.quick ? 1 : 5;
  double best_rate = 0.0;
  for (int r = 0; r < repetitions; ++r) {
    const std::uint64_t before = tree.context()->tick_count;
    const auto start = Clock::now();
    double elapsed = 0.0;
    do {
      for (int i = 0; i < 200; ++i) tree.tickExactlyOnce();
      elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    } while (elapsed < run_s);
    const double rate = static_cast<double>(tree.context()->tick_count - before) / elapsed;
    best_rate = std::max(best_rate, rate);
  }
  figures.push_back({"bt_ticks_per_s", best_rate, "ticks/s", ">= 2e7"});
  figures.push_back({"bt_nodes", static_cast<double>(tree.nodes().size()), "nodes", ""});
  figures.push_back({"bt_ns_per_node_tick", 1e9 / best_rate, "ns", ""});
}

}  // namespace evb::bench
