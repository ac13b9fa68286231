// One headless trial of a layout written by a test (a variant of a shipped scenario, a generated
// one): the robot alone, seed 1, the file in a temporary folder outside assets/.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "server/mission/run.h"

namespace evb::server::testing {

/// How the run ended and the trial's result.
struct LayoutRun {
  RunStatus status = RunStatus::kCreated;
  std::string failure;  // the run's message when it did not finish
  TrialResult trial;
};

/// Writes the layout to `<tmp>/evb-<name>-<pid>/<name>.json` and runs one trial of it to the end.
inline LayoutRun runLayout(const nlohmann::ordered_json& layout, const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("evb-" + name + "-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / (name + ".json");
  std::ofstream(file) << layout.dump(1);

  RunConfig config;
  config.scenario = file.string();
  config.seed = 1;
  config.operator_mode = OperatorMode::kNone;
  config.source_root = EVB_SOURCE_ROOT;
  Run run(name, config);
  run.start();
  run.wait();
  const auto snapshot = run.snapshot();
  LayoutRun result{snapshot->status, snapshot->failure.value_or(""), run.trialResult()};
  fs::remove_all(dir);
  return result;
}

}  // namespace evb::server::testing
