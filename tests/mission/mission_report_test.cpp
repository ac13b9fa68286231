// The results table and report JSON summarise trials the way the paper's tables do.
#include "server/mission/mission_report.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace evb::server {
namespace {

MissionReport twoTrials() {
  MissionReport report;
  report.scenario = "case_a";
  report.class_order = {"cover_plate_a", "battery_module"};
  for (int i = 0; i < 2; ++i) {
    TrialResult trial;
    trial.seed = 1 + i;
    trial.sim_time_s = 600.0 + 120.0 * i;
    trial.classes["cover_plate_a"] = {5, 5, 100.0 + 20.0 * i};
    trial.classes["battery_module"] = {8 - i, 8, 300.0};
    trial.parts.push_back(
        {"battery_module_1", "battery_module", i == 0 ? "placed" : "dropped", i + 1, 30.0});
    if (i == 1) {
      trial.parts.back().failure_reason = "navigate: blocked";
      trial.parts.back().failure_attempt = 2;
    }
    report.trials.push_back(trial);
  }
  return report;
}

TEST(MissionReport, SummaryCountsPlacedPartsAndMeanTimes) {
  const nlohmann::json json = nlohmann::json::parse(toJson(twoTrials()));
  EXPECT_EQ(json["seeds"], nlohmann::json::array({1, 2}));
  EXPECT_EQ(json["summary"]["placed"], 5 + 8 + 5 + 7);
  EXPECT_EQ(json["summary"]["total"], 26);
  EXPECT_NEAR(json["summary"]["success_rate"].get<double>(), 25.0 / 26.0, 1e-12);
  EXPECT_NEAR(json["summary"]["sim_time_s_mean"].get<double>(), 660.0, 1e-9);
  const auto& plates = json["summary"]["classes"]["cover_plate_a"];
  EXPECT_NEAR(plates["time_s_mean"].get<double>(), 110.0, 1e-9);
  // Sample standard deviation of {100, 120}.
  EXPECT_NEAR(plates["time_s_std"].get<double>(), std::sqrt(200.0), 1e-9);
  EXPECT_EQ(json["trials"][1]["parts"][0]["outcome"], "dropped");
  EXPECT_EQ(json["trials"][1]["parts"][0]["attempts"], 2);
  EXPECT_EQ(json["trials"][1]["parts"][0]["failure_reason"], "navigate: blocked");
  EXPECT_EQ(json["trials"][1]["parts"][0]["failure_attempt"], 2);
  EXPECT_EQ(json["trials"][0]["parts"][0]["failure_reason"], "");
}

TEST(MissionReport, TablePrintsClassesInCollectionOrderAndTotals) {
  const std::string table = formatResultsTable(twoTrials());
  const auto plates = table.find("cover_plate_a");
  const auto modules = table.find("battery_module");
  ASSERT_NE(plates, std::string::npos);
  ASSERT_NE(modules, std::string::npos);
  EXPECT_LT(plates, modules);
  EXPECT_NE(table.find("93.8%"), std::string::npos) << table;  // 15 of 16 modules
  EXPECT_NE(table.find("96.2%"), std::string::npos) << table;  // 25 of 26 in total
}

TEST(MissionReport, EmptyReportHasZeroRateNotNaN) {
  MissionReport report;
  report.scenario = "mini";
  const nlohmann::json json = nlohmann::json::parse(toJson(report));
  EXPECT_EQ(json["summary"]["success_rate"], 0.0);
  EXPECT_NE(formatResultsTable(report).find("total"), std::string::npos);
}

}  // namespace
}  // namespace evb::server
