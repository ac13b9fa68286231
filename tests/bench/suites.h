// Entry points of each module's benchmark suite (one file per module in tests/bench/).
#pragma once

#include <vector>

#include "tests/bench/bench.h"

namespace evb::bench {

void runBtBench(const Options& options, std::vector<Figure>& figures);
void runSensorsBench(const Options& options, std::vector<Figure>& figures);
void runPerceptionBench(const Options& options, std::vector<Figure>& figures);
void runSelfInitBench(const Options& options, std::vector<Figure>& figures);
void runArmBench(const Options& options, std::vector<Figure>& figures);
void runNavBench(const Options& options, std::vector<Figure>& figures);
void runNavWorldBench(const Options& options, std::vector<Figure>& figures);
void runSimBench(const Options& options, std::vector<Figure>& figures);

}  // namespace evb::bench
