// Shared by the world tests: a shipped scenario's world, its sensors and the simulated robot on
// them, wired as a run wires them (without the tree).
#pragma once

#include <memory>
#include <string>

#include "bt/skills/sim_robot.h"
#include "sim/sensors.h"
#include "sim/world.h"

namespace evb::skills::testing {

struct WorldRobot {
  explicit WorldRobot(const std::string& scenario, std::uint64_t seed = 1,
                      bool arm_at_look_at_table = false)
      : world(sim::World::load(scenario, EVB_SOURCE_ROOT, seed)) {
    if (arm_at_look_at_table) world->setArmPositions(world->scenario().look_at_table_rad);
    sim::SensorsOptions sensor_options = sim::SensorsOptions::kmrIiwaDefaults();
    sensor_options.seed = seed * 31 + 7;
    sensors = std::make_unique<sim::Sensors>(sensor_options);
    SimRobotOptions options;
    options.source_root = EVB_SOURCE_ROOT;
    options.seed = seed;
    robot = std::make_unique<SimRobot>(*world, *sensors, options);
  }

  /// Steps world and robot by 10 ms control ticks for `seconds` of sim time.
  void step(double seconds) {
    for (double t = 0.0; t < seconds - 1e-9; t += 0.01) {
      world->step(0.01);
      robot->update(0.01);
    }
  }

  std::unique_ptr<sim::World> world;
  std::unique_ptr<sim::Sensors> sensors;
  std::unique_ptr<SimRobot> robot;
};

}  // namespace evb::skills::testing
