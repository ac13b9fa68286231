// The whole mission, headless, on the mini scenario (one part per class), in each operator mode a
// headless run can have: every part must end in its own bin.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "server/mission/run.h"
#include "tests/e2e/layout_run.h"

namespace evb::server {
namespace {

// A web-mode run stands for a person answering every request through the page; here the
// simulated person answers each one as soon as it is pending.
TrialResult runMini(std::uint64_t seed, OperatorMode mode, double operator_faults = 0.0) {
  RunConfig config;
  config.scenario = "mini";
  config.seed = seed;
  config.operator_fault_probability = operator_faults;
  config.operator_mode = mode;
  config.source_root = EVB_SOURCE_ROOT;
  Run run("e2e", config);
  run.start();
  if (mode == OperatorMode::kWeb) {
    while (true) {
      const RunStatus status = run.snapshot()->status;
      if (status != RunStatus::kRunning && status != RunStatus::kCreated) break;
      if (run.pendingOperatorRequest()) {
        try {
          run.answerOperatorAutomatically();
        } catch (const RunStateError&) {
          // The request ended between the two calls.
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  run.wait();
  const auto snapshot = run.snapshot();
  EXPECT_EQ(snapshot->status, RunStatus::kFinished) << snapshot->failure.value_or("");
  return run.trialResult();
}

void expectAllPlaced(const TrialResult& trial) {
  ASSERT_EQ(trial.parts.size(), 4u);
  for (const PartResult& part : trial.parts) {
    EXPECT_EQ(part.outcome, "placed") << part.id << " after " << part.attempts << " attempts";
    EXPECT_GE(part.attempts, 1) << part.id;
  }
  for (const auto& [name, result] : trial.classes) {
    EXPECT_EQ(result.placed, result.total) << name;
    EXPECT_GT(result.time_s, 0.0) << name;
  }
  EXPECT_LT(trial.sim_time_s, 15 * 60.0);
}

TEST(MiniMission, TheRobotAloneInitialisesEveryPartItself) {
  const TrialResult trial = runMini(1, OperatorMode::kNone);
  expectAllPlaced(trial);
  EXPECT_EQ(trial.operator_requests, 0);
  EXPECT_DOUBLE_EQ(trial.operator_time_s, 0.0);
  EXPECT_GE(trial.self_initialisations, 4);
  EXPECT_EQ(trial.operator_fallbacks, 0);
}

TEST(MiniMission, TheSimulatedPersonIsAskedOnlyWhereTheRobotFoundNothing) {
  const TrialResult trial = runMini(1, OperatorMode::kSim);
  expectAllPlaced(trial);
  EXPECT_GE(trial.self_initialisations, 4);
  // Every request is a fallback.
  EXPECT_EQ(trial.operator_requests, trial.operator_fallbacks);
}

TEST(MiniMission, EveryPartEndsInItsOwnBinWhenAPersonAnswersEveryRequest) {
  const TrialResult trial = runMini(1, OperatorMode::kWeb);
  expectAllPlaced(trial);
  // A person initialised every part (answered at once here, so little operator time); the
  // robot did not try itself.
  EXPECT_GE(trial.operator_requests, 4);
  EXPECT_GT(trial.operator_time_s, 0.0);
  EXPECT_EQ(trial.self_init_attempts, 0);
  EXPECT_EQ(trial.self_initialisations, 0);
  EXPECT_EQ(trial.operator_faults, 0);
}

// Half of the simulated operator's answers are wrong (points swapped, on another part, one left
// out, off the corners): the quality gate must reject each one and the request be asked again.
TEST(MiniMission, EveryWrongAnswerIsCaughtAndAskedAgain) {
  const TrialResult trial = runMini(2, OperatorMode::kWeb, 0.5);
  EXPECT_GE(trial.operator_faults, 2);
  EXPECT_EQ(trial.operator_faults_accepted, 0);
  EXPECT_GE(trial.operator_rejections, trial.operator_faults);
  for (const PartResult& part : trial.parts) {
    EXPECT_EQ(part.outcome, "placed") << part.id << " after " << part.attempts << " attempts";
  }
}

// The mini layout with its view points beside one long side only: the parts against the far wall
// are never seen whole, so the robot gives them up without having detected them. The report must
// still say why each one stayed in the tray.
TEST(MiniMission, APartNeverSeenIsGivenUpWithTheSearchsReason) {
  std::ifstream in(std::string(EVB_SOURCE_ROOT) + "/assets/scenarios/mini.json");
  nlohmann::ordered_json layout = nlohmann::ordered_json::parse(in);
  nlohmann::ordered_json near_side = nlohmann::ordered_json::object();
  for (const auto& [id, view] : layout["view_points"].items()) {
    if (view["side"] == "bottom") near_side[id] = view;
  }
  layout["view_points"] = near_side;
  const testing::LayoutRun run = testing::runLayout(layout, "mini_near_side");
  ASSERT_EQ(run.status, RunStatus::kFinished) << run.failure;
  const TrialResult& trial = run.trial;
  std::set<std::string> unseen;
  for (const PartResult& part : trial.parts) {
    if (part.outcome == "placed") continue;
    EXPECT_EQ(part.outcome, "not_detected") << part.id;
    EXPECT_EQ(part.failure_reason.rfind("DetectObject: not_detected", 0), 0u)
        << part.id << ": \"" << part.failure_reason << "\"";
    unseen.insert(part.id);
  }
  // The parts against the far wall are never whole in a near-side image; the plate A near the
  // middle is.
  EXPECT_TRUE(unseen.count("cover_plate_b_1"));
  EXPECT_TRUE(unseen.count("l_bracket_1"));
  EXPECT_FALSE(unseen.count("cover_plate_a_1"));
}

}  // namespace
}  // namespace evb::server
