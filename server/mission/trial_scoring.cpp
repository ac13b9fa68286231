// A trial's result for the report: each part's outcome judged from the world's truth now (the
// scoring side may read it), the robot's own account of each part from the ledger.
#include "server/mission/trial_scoring.h"

#include <map>

#include "sim/scoring.h"
#include "sim/world.h"

namespace evb::server {

TrialResult scoreTrial(const mission::SimulatedTrial& simulated, std::uint64_t seed,
                       double wall_time_s, const std::map<std::string, double>& class_time_s) {
  const sim::World& world = simulated.world();
  const mission::KmrRobot& robot = simulated.robot();
  TrialResult trial;
  trial.seed = seed;
  trial.sim_time_s = world.time();
  trial.wall_time_s = wall_time_s;
  trial.operator_time_s = robot.desk().operatorTimeS();
  trial.operator_requests = robot.desk().requests();
  trial.operator_rejections = robot.desk().rejections();
  trial.operator_faults = simulated.person().faults();
  trial.operator_faults_accepted = simulated.person().faultsAccepted();
  trial.searches_ended_by_depth = robot.detectionDriver().searchesEndedByDepth();
  trial.self_init_attempts = robot.detectionDriver().selfInitAttempts();
  trial.self_initialisations = robot.detectionDriver().selfInitialisations();
  trial.operator_fallbacks = robot.detectionDriver().operatorFallbacks();
  const std::vector<sim::PartState> parts = world.partStates();
  const std::vector<sim::PartScore> scores =
      sim::scoreParts(world.scenario(), world.catalog(), parts);
  const auto& logs = simulated.ledger().logs();
  // Reasons of parts given up unnamed (none was detected in that cycle), taken in turn by the
  // class's parts not placed whose log has no reason.
  std::map<sim::PartClass, std::size_t> unnamed_taken;
  const auto& unnamed = simulated.ledger().unnamedGiveUps();
  for (const sim::PartScore& score : scores) {
    PartResult part;
    part.id = score.id;
    part.part_class = std::string(sim::toString(score.part_class));
    const auto log = logs.find(score.id);
    const mission::PartLog* entry = log == logs.end() ? nullptr : &log->second;
    switch (score.location) {
      case sim::PartLocation::kInOwnBin:
        part.outcome = "placed";
        break;
      case sim::PartLocation::kInWrongBin:
        part.outcome = "wrong_bin";
        break;
      case sim::PartLocation::kHeld:
        part.outcome = "held";
        break;
      case sim::PartLocation::kOnFloor:
        part.outcome = entry != nullptr && entry->dropped ? "dropped" : "on_floor";
        break;
      case sim::PartLocation::kInTray:
        part.outcome = entry == nullptr || entry->detections == 0 ? "not_detected"
                       : entry->attempts == 0                     ? "not_reached"
                                                                  : "not_grasped";
        break;
      case sim::PartLocation::kElsewhere:
        part.outcome = "elsewhere";
        break;
    }
    for (const sim::PartState& state : parts) {
      if (state.id != score.id) continue;
      const Eigen::Vector3d p = state.X_WO.translation();
      part.final_position_m = {p.x(), p.y(), p.z()};
    }
    if (entry != nullptr && part.outcome != "placed") {
      // The tree's reason when it gave the part up (the skill's message that ended its last
      // try), else the robot's last failed action on it.
      part.failure_reason = entry->given_up ? entry->give_up_reason : entry->last_failure;
      part.failure_attempt = entry->given_up ? entry->attempts : entry->last_failure_attempt;
    }
    if (part.outcome != "placed" && part.failure_reason.empty()) {
      const auto reasons = unnamed.find(score.part_class);
      std::size_t& taken = unnamed_taken[score.part_class];
      if (reasons != unnamed.end() && taken < reasons->second.size()) {
        part.failure_reason = reasons->second[taken++];
      }
    }
    if (entry != nullptr) {
      part.attempts = entry->attempts;
      if (entry->release_time_s >= 0 && entry->first_request_time_s >= 0) {
        part.time_s = entry->release_time_s - entry->first_request_time_s;
      }
    }
    ClassResult& result = trial.classes[part.part_class];
    ++result.total;
    result.placed += part.outcome == "placed";
    trial.parts.push_back(std::move(part));
  }
  for (auto& [name, result] : trial.classes) {
    auto it = class_time_s.find("collect_" + name);
    result.time_s = it == class_time_s.end() ? 0.0 : it->second;
  }
  return trial;
}

}  // namespace evb::server
