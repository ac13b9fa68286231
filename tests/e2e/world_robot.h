// Shared by the world tests: a shipped scenario's simulated trial (world, sensors, the robot on
// them, the simulated person), wired as a run wires it, without the tree.
#pragma once

#include <memory>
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

}  // namespace evb::skills::testing
