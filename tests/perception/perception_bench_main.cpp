// evb_perception_bench: runs the perception benchmark suite alone and prints its figures (the same
// suite build/evbsort-bench runs). Usage: evb_perception_bench [--quick] [--self-init]
#include <cstdio>
#include <cstring>

#include "tests/bench/suites.h"

int main(int argc, char** argv) {
  evb::bench::Options options;
  for (int i = 1; i < argc; ++i) options.quick |= std::strcmp(argv[i], "--quick") == 0;
  options.source_root = EVB_SOURCE_ROOT;
  std::vector<evb::bench::Figure> figures;
  try {
    // --self-init: only the self-initialisation figures (the tracker's take minutes).
    bool self_init_only = false;
    for (int i = 1; i < argc; ++i) self_init_only |= std::strcmp(argv[i], "--self-init") == 0;
    if (!self_init_only) evb::bench::runPerceptionBench(options, figures);
    evb::bench::runSelfInitBench(options, figures);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  for (const auto& f : figures) {
    std::printf("%-42s %12.4f %-4s %s\n", f.name.c_str(), f.value, f.unit.c_str(),
                f.target.c_str());
  }
  return 0;
}
