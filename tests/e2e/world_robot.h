// Shared by the world tests: a shipped scenario's simulated trial (world, sensors, the robot on
// them, the simulated person), wired as a run wires it, without the tree.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "server/mission/simulated_trial.h"
#include "sim/world.h"

namespace evb::skills::testing {

struct WorldRobot {
  explicit WorldRobot(const std::string& scenario, std::uint64_t seed = 1,
                      bool arm_at_look_at_table = false)
      : trial(std::make_unique<mission::SimulatedTrial>(options(scenario, seed))),
        world(&trial->world()),
        robot(&trial->robot()) {
    if (arm_at_look_at_table) world->setArmPositions(world->scenario().look_at_table_rad);
  }

  static mission::SimulatedTrialOptions options(const std::string& scenario, std::uint64_t seed) {
    mission::SimulatedTrialOptions options;
    options.scenario = scenario;
    options.source_root = EVB_SOURCE_ROOT;
    options.seed = seed;
    return options;
  }

  /// Steps world, robot and the simulated person by 10 ms control ticks for `seconds`.
  void step(double seconds) { trial->run(seconds); }

  std::unique_ptr<mission::SimulatedTrial> trial;
  sim::World* world;
  mission::KmrRobot* robot;
};

// A layout written to a folder of its own outside assets/, removed with it.
class LayoutFile {
 public:
  LayoutFile(const nlohmann::json& doc, const std::string& name)
      : dir_(std::filesystem::temp_directory_path() /
             ("evb-" + name + "-" + std::to_string(::getpid()))) {
    std::filesystem::create_directories(dir_);
    std::ofstream(path()) << doc.dump(1);
  }
  ~LayoutFile() { std::filesystem::remove_all(dir_); }
  LayoutFile(const LayoutFile&) = delete;
  LayoutFile& operator=(const LayoutFile&) = delete;
  std::string path() const { return (dir_ / "layout.json").string(); }

 private:
  std::filesystem::path dir_;
};

}  // namespace evb::skills::testing
