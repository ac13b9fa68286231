// The registry of benchmark suites: one line per module (declared in suites.h).
#include "tests/bench/suites.h"

namespace evb::bench {

const std::vector<Suite>& allSuites() {
  static const std::vector<Suite> suites = {
      {"bt", &runBtBench},
      {"sensors", &runSensorsBench},
      {"perception",
       [](const Options& options, std::vector<Figure>& figures) {
         runPerceptionBench(options, figures);
         runSelfInitBench(options, figures);
       }},
      {"arm", &runArmBench},
      {"nav", &runNavBench},
      {"sim", &runSimBench},
      {"nav_world", &runNavWorldBench},
  };
  return suites;
}

}  // namespace evb::bench
