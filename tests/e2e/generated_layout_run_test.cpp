// A whole mission on a workstation nobody wrote poses for: a generated layout with a 1.6 m tray,
// parts at any yaw, the bins wherever the generator put them; the robot computes its view points,
// viewing configuration, candidate base poses and place poses, and must place every part.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "server/cli/scenario_generator.h"
#include "server/mission/run.h"
#include "tests/e2e/layout_run.h"

namespace evb::server {
namespace {

TEST(GeneratedLayoutMission, AShortTrayWithTurnedPartsIsClearedWithoutAHandWrittenPose) {
  GeneratorOptions options;
  options.seed = 5;
  options.tray_size_m = Eigen::Vector2d(1.6, 1.2);
  options.counts = PartCounts{1, 1, 2, 2};
  const nlohmann::ordered_json layout = generateScenario(options, EVB_SOURCE_ROOT);
  ASSERT_FALSE(layout.contains("view_points"));
  ASSERT_FALSE(layout.contains("candidate_base_poses"));
  int turned = 0;
  for (const auto& part : layout["parts"]) {
    const double yaw = std::fmod(std::abs(part["pose"]["yaw_deg"].get<double>()), 90.0);
    turned += std::min(yaw, 90.0 - yaw) >= 10.0 ? 1 : 0;
  }
  EXPECT_GE(turned, 1) << "the layout should hold parts off the axes";

  const testing::LayoutRun run = testing::runLayout(layout, "short_tray");
  ASSERT_EQ(run.status, RunStatus::kFinished) << run.failure;
  const TrialResult& trial = run.trial;
  ASSERT_EQ(trial.parts.size(), 6u);
  for (const PartResult& part : trial.parts) {
    EXPECT_EQ(part.outcome, "placed") << part.id << ": " << part.failure_reason;
  }
  EXPECT_EQ(trial.operator_requests, 0);
}

}  // namespace
}  // namespace evb::server
