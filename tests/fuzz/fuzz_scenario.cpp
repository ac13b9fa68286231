// Fuzz target: the scenario loader (and the catalogue and robot files a scenario names, resolved
// against the project's assets/). Any text either loads as a valid scenario or throws
// ScenarioError naming the file and the JSON path; anything else counts as a finding. The loader
// reads files, so each input is written to one scratch file of this process first.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "sim/scenario.h"
#include "sim/scenario_error.h"

#ifndef EVB_SOURCE_ROOT
#error "EVB_SOURCE_ROOT must name the repository root (for assets/)"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = (std::filesystem::temp_directory_path() /
                                   ("evb_fuzz_scenario_" + std::to_string(getpid()) + ".json"))
                                      .string();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const evb::sim::Scenario scenario =
        evb::sim::loadScenario(path, std::string(EVB_SOURCE_ROOT) + "/assets");
    (void)evb::sim::staticSceneBodies(scenario);
  } catch (const evb::sim::ScenarioError&) {
    // A clear error naming the file and the JSON path: the expected answer.
  }
  return 0;
}
