// Scenario loading: the shipped case studies and every validation error naming its JSON path.
#include "sim/scenario.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>

#include "sim/scoring.h"
#include "tests/sim/world_test_util.h"

namespace evb::sim {
namespace {

TEST(Scenario, CaseAHasThePapersPartsBinsAndOrder) {
  const Scenario& s = testing::assets("case_a").scenario;
  std::map<PartClass, int> count;
  for (const PartSpec& p : s.parts) count[p.part_class]++;
  EXPECT_EQ(count[PartClass::kCoverPlateA], 5);
  EXPECT_EQ(count[PartClass::kCoverPlateB], 3);
  EXPECT_EQ(count[PartClass::kBatteryModule], 8);
  EXPECT_EQ(count[PartClass::kLBracket], 7);
  ASSERT_EQ(s.collection_order.size(), 4u);
  EXPECT_EQ(s.collection_order[0].part_class, PartClass::kCoverPlateA);
  EXPECT_EQ(s.collection_order[2].n_objects, 8);
  EXPECT_EQ(s.collection_order[2].bin_id, "bin_battery_module");
  for (PartClass c : kAllPartClasses) ASSERT_NE(s.binFor(c), nullptr);
  EXPECT_EQ(s.view_points.size(), 8u);  // four per long side: the camera sees 0.87 m of 2.2
  EXPECT_TRUE(s.basePose("top_5").has_value());
  EXPECT_TRUE(s.basePose("place_l_bracket").has_value());
  EXPECT_EQ(s.look_at_table_rad.size(), 7u);
  EXPECT_FALSE(s.obstacle_policy.enabled);
  // Case A clusters each class on one side, except the battery modules.
  for (PartClass c : {PartClass::kCoverPlateA, PartClass::kCoverPlateB, PartClass::kLBracket}) {
    int top = 0, bottom = 0;
    for (const PartSpec& p : s.parts) {
      if (p.part_class == c) (p.pose.y > 0 ? top : bottom)++;
    }
    EXPECT_TRUE(top == 0 || bottom == 0) << toString(c);
  }
  // Start pose at least 3 m from the table.
  double dx = std::max(0.0, std::abs(s.start_pose.x) - s.tray.table_size_m.x() / 2);
  double dy = std::max(0.0, std::abs(s.start_pose.y) - s.tray.table_size_m.y() / 2);
  EXPECT_GE(std::hypot(dx, dy), 3.0);
}

TEST(Scenario, CaseBSplitsEveryClassAndEnablesObstacles) {
  const Scenario& s = testing::assets("case_b").scenario;
  EXPECT_EQ(s.parts.size(), 23u);
  for (PartClass c : kAllPartClasses) {
    int top = 0, bottom = 0;
    for (const PartSpec& p : s.parts) {
      if (p.part_class == c) (p.pose.y > 0 ? top : bottom)++;
    }
    EXPECT_GT(top, 0) << toString(c);
    EXPECT_GT(bottom, 0) << toString(c);
    EXPECT_GE(std::max(top, bottom), 2) << toString(c);
  }
  EXPECT_TRUE(s.obstacle_policy.enabled);
  EXPECT_DOUBLE_EQ(s.obstacle_policy.ahead_min_m, 1.5);
  EXPECT_DOUBLE_EQ(s.obstacle_policy.ahead_max_m, 3.0);
  EXPECT_EQ(s.obstacle_policy.shapes.size(), 2u);
}

TEST(Scenario, MiniHasOnePartPerClassAndEveryPartScoresInTheTray) {
  const auto& a = testing::assets("mini");
  EXPECT_EQ(a.scenario.parts.size(), 4u);
  std::vector<PartState> states;
  for (const PartSpec& p : a.scenario.parts) {
    PartState s;
    s.id = p.id;
    s.part_class = p.part_class;
    s.X_WO = p.X_WO;
    states.push_back(s);
  }
  for (const PartScore& s : scoreParts(a.scenario, a.catalog, states)) {
    EXPECT_EQ(s.location, PartLocation::kInTray) << s.id;
  }
}

// Loads case_a after editing its JSON; returns the error message ("" if it loaded).
std::string loadEdited(const std::function<void(nlohmann::json&)>& edit) {
  std::string src = scenarioPath("case_a", testing::sourceRoot());
  nlohmann::json doc;
  std::ifstream(src) >> doc;
  edit(doc);
  // One file per test process: ctest runs the discovered tests in parallel processes.
  std::string path =
      ::testing::TempDir() + "edited_scenario_" + std::to_string(::getpid()) + ".json";
  std::ofstream(path) << doc.dump(1);
  try {
    loadScenario(path, testing::sourceRoot() + "/assets");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

TEST(ScenarioValidation, UnknownKeyIsReportedWithItsPath) {
  std::string m = loadEdited([](nlohmann::json& d) { d["parts"][2]["colour"] = "red"; });
  EXPECT_NE(m.find("/parts/2/colour"), std::string::npos) << m;
  EXPECT_NE(m.find("unknown field"), std::string::npos) << m;
}

TEST(ScenarioValidation, MissingFieldIsReportedWithItsPath) {
  std::string m = loadEdited([](nlohmann::json& d) { d["bins"][1].erase("place_pose"); });
  EXPECT_NE(m.find("/bins/1"), std::string::npos) << m;
  EXPECT_NE(m.find("missing field \"place_pose\""), std::string::npos) << m;
}

TEST(ScenarioValidation, WrongTypeIsReported) {
  std::string m = loadEdited([](nlohmann::json& d) { d["tray"]["floor_top_z_m"] = "high"; });
  EXPECT_NE(m.find("/tray/floor_top_z_m"), std::string::npos) << m;
  EXPECT_NE(m.find("expected a number"), std::string::npos) << m;
}

TEST(ScenarioValidation, OverlappingPartsAreRejected) {
  std::string m = loadEdited([](nlohmann::json& d) {
    d["parts"][1]["pose"] = d["parts"][0]["pose"];
    d["parts"][1]["pose"]["x"] = d["parts"][0]["pose"]["x"].get<double>() + 0.1;
  });
  EXPECT_NE(m.find("/parts/1/pose"), std::string::npos) << m;
  EXPECT_NE(m.find("overlaps"), std::string::npos) << m;
}

TEST(ScenarioValidation, PartOutsideTheTrayIsRejected) {
  std::string m = loadEdited([](nlohmann::json& d) { d["parts"][0]["pose"]["y"] = -0.9; });
  EXPECT_NE(m.find("/parts/0/pose"), std::string::npos) << m;
  EXPECT_NE(m.find("outside the tray"), std::string::npos) << m;
}

TEST(ScenarioValidation, ClassWithoutBinIsRejected) {
  std::string m = loadEdited([](nlohmann::json& d) {
    auto& bins = d["bins"];
    for (std::size_t i = 0; i < bins.size(); ++i) {
      if (bins[i]["class"] == "l_bracket") bins.erase(i);
    }
  });
  EXPECT_NE(m.find("/bins"), std::string::npos) << m;
  EXPECT_NE(m.find("no bin for class l_bracket"), std::string::npos) << m;
}

TEST(ScenarioValidation, UnknownClassBadIdAndBadAttemptsAreRejected) {
  std::string m1 = loadEdited([](nlohmann::json& d) { d["parts"][3]["class"] = "screw"; });
  EXPECT_NE(m1.find("/parts/3/class"), std::string::npos) << m1;
  std::string m2 = loadEdited([](nlohmann::json& d) { d["parts"][3]["id"] = "module_9"; });
  EXPECT_NE(m2.find("/parts/3/id"), std::string::npos) << m2;
  std::string m3 =
      loadEdited([](nlohmann::json& d) { d["collection_order"][1]["n_attempts"] = 0; });
  EXPECT_NE(m3.find("/collection_order/1/n_attempts"), std::string::npos) << m3;
}

TEST(ScenarioValidation, UnreachableBinAndBlockedPosesAreRejected) {
  std::string m1 = loadEdited([](nlohmann::json& d) { d["bins"][0]["pose"]["x"] = -3.5; });
  EXPECT_NE(m1.find("/bins/0/place_pose"), std::string::npos) << m1;
  EXPECT_NE(m1.find("unreachable"), std::string::npos) << m1;
  std::string m2 =
      loadEdited([](nlohmann::json& d) { d["view_points"]["top_view_2"]["pose"]["y"] = 0.5; });
  EXPECT_NE(m2.find("/view_points/top_view_2"), std::string::npos) << m2;
  EXPECT_NE(m2.find("table"), std::string::npos) << m2;
  std::string m3 = loadEdited([](nlohmann::json& d) {
    d["parts"][0]["pose"]["x"] = 0.0;
    d["parts"][0]["pose"]["y"] = 0.0;
  });
  EXPECT_FALSE(m3.empty());
}

TEST(ScenarioValidation, ShippedFilesLoadUnchanged) {
  EXPECT_EQ(loadEdited([](nlohmann::json&) {}), "");
}

}  // namespace
}  // namespace evb::sim
