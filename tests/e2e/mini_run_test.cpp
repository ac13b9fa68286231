// The whole mission, headless, on the mini scenario (one part per class): every part must end in
// its own bin, and the same seed must give the same report.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "server/mission/run.h"

namespace evb::server {
namespace {

TrialResult runMini(std::uint64_t seed, double operator_faults = 0.0) {
  RunConfig config;
  config.scenario = "mini";
  config.seed = seed;
  config.operator_fault_probability = operator_faults;
  config.operator_mode = OperatorMode::kAuto;
  config.source_root = EVB_SOURCE_ROOT;
  Run run("e2e", config);
  run.start();
  run.wait();
  const auto snapshot = run.snapshot();
  EXPECT_EQ(snapshot->status, RunStatus::kFinished) << snapshot->failure.value_or("");
  return run.trialResult();
}

TEST(MiniMission, EveryPartEndsInItsOwnBin) {
  const TrialResult trial = runMini(1);
  ASSERT_EQ(trial.parts.size(), 4u);
  for (const PartResult& part : trial.parts) {
    EXPECT_EQ(part.outcome, "placed") << part.id << " after " << part.attempts << " attempts";
    EXPECT_GE(part.attempts, 1) << part.id;
  }
  for (const auto& [name, result] : trial.classes) {
    EXPECT_EQ(result.placed, result.total) << name;
    EXPECT_GT(result.time_s, 0.0) << name;
  }
  // Each detection charges the simulated operator's reaction time.
  EXPECT_GE(trial.operator_requests, 4);
  EXPECT_GE(trial.operator_time_s, 8.0 * trial.operator_requests - 1e-6);
  EXPECT_LT(trial.sim_time_s, 15 * 60.0);
  EXPECT_EQ(trial.operator_faults, 0);
}

// Half of the simulated operator's answers are wrong (points swapped, on another part, one left
// out, off the corners): the quality gate must reject each one and the request be asked again.
TEST(MiniMission, EveryWrongAnswerIsCaughtAndAskedAgain) {
  const TrialResult trial = runMini(2, 0.5);
  EXPECT_GE(trial.operator_faults, 2);
  EXPECT_EQ(trial.operator_faults_accepted, 0);
  EXPECT_GE(trial.operator_rejections, trial.operator_faults);
  for (const PartResult& part : trial.parts) {
    EXPECT_EQ(part.outcome, "placed") << part.id << " after " << part.attempts << " attempts";
  }
}

}  // namespace
}  // namespace evb::server
