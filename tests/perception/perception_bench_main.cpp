// evb_perception_bench: runs the perception benchmark suite alone and prints its figures (the same
// suite build/evbsort-bench runs). Usage: evb_perception_bench [--quick]
#include <cstdio>
#include <cstring>

#include "tests/bench/suites.h"

int main(int argc, char** argv) {
  evb::bench::Options options;
  options.quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  options.source_root = EVB_SOURCE_ROOT;
  std::vector<evb::bench::Figure> figures;
  try {
    evb::bench::runPerceptionBench(options, figures);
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
