// Scoring of a simulated trial: what became of every part, per class, and the operator's figures.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "server/mission/mission_report.h"
#include "server/mission/simulated_trial.h"

namespace evb::server {

/// The trial's result as the report gives it, now. `class_time_s` is the time spent in each
/// class's subtree ("collect_<class>"), as the run measured it from the tree's status changes.
TrialResult scoreTrial(const mission::SimulatedTrial& simulated, std::uint64_t seed,
                       double wall_time_s, const std::map<std::string, double>& class_time_s);

}  // namespace evb::server
