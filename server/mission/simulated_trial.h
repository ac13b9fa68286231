// One simulated trial's cell, wired as a run wires it (without the tree): the World and its
// Sensors, the robot I/O over them, the KMR iiwa's Robot, the simulated person at the operator
// desk, case B's environment and the report's bookkeeping.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "server/mission/environment.h"
#include "server/mission/kmr_robot.h"
#include "server/mission/part_ledger.h"
#include "server/mission/seed_streams.h"
#include "server/mission/sim_robot_io.h"
#include "server/mission/simulated_operator_agent.h"

namespace evb::sim {
class World;
class Sensors;
}  // namespace evb::sim

namespace evb::mission {

struct SimulatedTrialOptions {
  std::string scenario = "mini";  // a shipped scenario's name or a path to a scenario JSON
  std::string source_root;        // repository root (assets/)
  std::uint64_t seed = 1;
  SimulatedOperatorOptions person;  // answers_requests false: a person answers through the API
  KmrRobotOptions robot;            // models_dir defaults to <source_root>/assets/models
  // Threads rendering each camera frame (0: every hardware thread). Trials run side by side use
  // 1, so that the cores go to the trials. The frames are the same either way.
  int render_threads = 0;
};

/// Owns every piece of a simulated trial; step() advances them by one control tick in the
/// order a real cell would: physics, the robot's own control, then the person at the desk.
class SimulatedTrial {
 public:
  /// Loads the scenario and builds the world; throws on a bad scenario (the message names it).
  explicit SimulatedTrial(const SimulatedTrialOptions& options);
  ~SimulatedTrial();
  SimulatedTrial(const SimulatedTrial&) = delete;
  SimulatedTrial& operator=(const SimulatedTrial&) = delete;

  /// Steps the world by dt_s, then the robot and the simulated person.
  void step(double dt_s);
  /// Steps for `seconds` of sim time in 10 ms control ticks.
  void run(double seconds);
  /// Puts the base at `pose` at once and re-localises there (setup and tests).
  void teleportBase(const sim::Pose2& pose);

  sim::World& world() { return *world_; }
  const sim::World& world() const { return *world_; }
  sim::Sensors& sensors() { return *sensors_; }
  SimRobotIo& io() { return *io_; }
  KmrRobot& robot() { return *robot_; }
  const KmrRobot& robot() const { return *robot_; }
  OperatorDesk& desk() { return robot_->desk(); }
  SimulatedOperatorAgent& person() { return *person_; }
  const SimulatedOperatorAgent& person() const { return *person_; }
  const PartLedger& ledger() const { return ledger_; }
  const SeedStreams& seeds() const { return seeds_; }

 private:
  SeedStreams seeds_;
  std::unique_ptr<sim::World> world_;
  std::unique_ptr<sim::Sensors> sensors_;
  std::unique_ptr<SimRobotIo> io_;
  PartLedger ledger_;
  std::unique_ptr<KmrRobot> robot_;
  std::unique_ptr<SimulatedOperatorAgent> person_;
  std::unique_ptr<Environment> environment_;
};

}  // namespace evb::mission
