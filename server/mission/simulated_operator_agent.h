// The simulated person at the operator desk of a headless run. Like a person looking at the
// scene, it may read ground truth: which parts of the class are really in view, and where.
#pragma once

#include <cstdint>

#include "perception/simulated_operator.h"

namespace evb::sim {
class World;
}
namespace evb::perception {
class Tracker;
}

namespace evb::mission {

class OperatorDesk;
class PartLedger;
class SimRobotIo;

struct SimulatedOperatorOptions {
  bool answers_requests = true;  // answers every request after its reaction time (headless)
  double reaction_time_s = 8.0;  // charged to the run (sim time) per answer
  double pixel_sigma_px = 2.0;
  double fault_probability = 0.0;  // it answers wrongly with this probability
};

/// Answers the desk's requests: picks the part of the class nearest to the robot among those
/// whose every init point is in view, and clicks its init points with noise (or a fault).
class SimulatedOperatorAgent {
 public:
  SimulatedOperatorAgent(sim::World& world, const SimRobotIo& io, OperatorDesk& desk,
                         const perception::Tracker& tracker, const PartLedger& ledger,
                         std::uint64_t seed, SimulatedOperatorOptions options);

  /// Once per control tick: answers a request whose reaction time is over.
  void update();
  /// Answers the pending request now (a web run's "answer for me"). Throws OperatorStateError
  /// when there is nothing to answer.
  void answerNow();

  /// Wrong answers given (faults injected), and how many of them the quality gate accepted.
  int faults() const { return faults_; }
  int faultsAccepted() const { return faults_accepted_; }

 private:
  struct Visible;
  std::vector<Visible> visibleParts(const sim::PartClass* only_class) const;

  sim::World& world_;
  const SimRobotIo& io_;
  OperatorDesk& desk_;
  const perception::Tracker& tracker_;
  const PartLedger& ledger_;
  SimulatedOperatorOptions options_;
  perception::SimulatedOperator person_;
  int faults_ = 0;
  int faults_accepted_ = 0;
};

}  // namespace evb::mission
