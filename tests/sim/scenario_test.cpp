// Scenario loading: the shipped case studies and every validation error naming its JSON path.
#include "sim/scenario.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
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

// The edited copy of case_a; one file per test process: ctest runs the discovered tests in
// parallel processes.
std::string editedPath() {
  return ::testing::TempDir() + "edited_scenario_" + std::to_string(::getpid()) + ".json";
}

// Loads the scenario text `text` from editedPath(); returns the error message ("" if it loaded).
std::string loadText(const std::string& text) {
  std::string path = editedPath();
  std::ofstream(path) << text;
  try {
    loadScenario(path, testing::sourceRoot() + "/assets");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

nlohmann::json caseA() {
  nlohmann::json doc;
  std::ifstream(scenarioPath("case_a", testing::sourceRoot())) >> doc;
  return doc;
}

// Loads case_a after editing its JSON; returns the error message ("" if it loaded).
std::string loadEdited(const std::function<void(nlohmann::json&)>& edit) {
  nlohmann::json doc = caseA();
  edit(doc);
  return loadText(doc.dump(1));
}

// The message is ScenarioError's "<file>: <json path>: <message>" for the edited file.
::testing::AssertionResult refusedAt(const std::string& message, const std::string& json_path) {
  std::string prefix = editedPath() + ": " + json_path + ": ";
  if (message.rfind(prefix, 0) == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "expected \"" << prefix << "...\", got \"" << message << "\"";
}

TEST(ScenarioValidation, UnknownKeyIsReportedWithItsPath) {
  std::string m = loadEdited([](nlohmann::json& d) { d["parts"][2]["colour"] = "red"; });
  EXPECT_NE(m.find("/parts/2/colour"), std::string::npos) << m;
  EXPECT_NE(m.find("unknown field"), std::string::npos) << m;
}

TEST(ScenarioValidation, MissingFieldIsReportedWithItsPath) {
  // place_pose may be left out (it is then computed); a bin's class may not.
  std::string m = loadEdited([](nlohmann::json& d) { d["bins"][1].erase("class"); });
  EXPECT_NE(m.find("/bins/1"), std::string::npos) << m;
  EXPECT_NE(m.find("missing field \"class\""), std::string::npos) << m;
}

TEST(ScenarioValidation, PosesMayBeLeftOutToBeComputed) {
  const std::string m = loadEdited([](nlohmann::json& d) {
    d.erase("view_points");
    d.erase("candidate_base_poses");
    d.erase("look_at_table_rad");
    for (nlohmann::json& bin : d["bins"]) bin.erase("place_pose");
  });
  EXPECT_EQ(m, "");
  // Given but empty is a mistake, not a request to compute them.
  const std::string empty =
      loadEdited([](nlohmann::json& d) { d["view_points"] = nlohmann::json::object(); });
  EXPECT_NE(empty.find("/view_points"), std::string::npos) << empty;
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
  for (const char* name : {"mini", "case_a", "case_b"}) {
    std::ifstream in(scenarioPath(name, testing::sourceRoot()));
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(loadText(text), "") << name;
  }
}

// --- hostile input: each is refused with "<file>: <json path>: <message>", none crashes

TEST(ScenarioHostileInput, NumberBeyondDoubleRangeIsReportedWithItsPath) {
  // nlohmann throws json::out_of_range (406) for 1e400 while parsing: no file, no path.
  std::string text = caseA().dump();  // compact: "key":value
  auto edited = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    std::size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return at == std::string::npos ? t : t.replace(at, from.size(), to);
  };
  std::string m1 = loadText(edited("\"floor_top_z_m\":0.55", "\"floor_top_z_m\":1e400"));
  EXPECT_TRUE(refusedAt(m1, "/tray/floor_top_z_m"));
  EXPECT_NE(m1.find("out of range: 1e400"), std::string::npos) << m1;
  // In an array, the element's index.
  std::string m2 = loadText(edited("\"min_m\":[-4.5,", "\"min_m\":[-1e400,"));
  EXPECT_TRUE(refusedAt(m2, "/workspace/min_m/0"));
  // A syntax error names where the parser was too.
  std::string m3 = loadText(edited("\"floor_top_z_m\":0.55", "\"floor_top_z_m\":0.55.5"));
  EXPECT_TRUE(refusedAt(m3, "/tray/floor_top_z_m"));
  EXPECT_NE(m3.find("invalid JSON"), std::string::npos) << m3;
}

TEST(ScenarioHostileInput, DirectoryGivenAsRobotCatalogOrTreeIsRefused) {
  // Robot and catalogue: std::ios_base::failure "basic_filebuf::underflow" escaped; the tree
  // directory was accepted (the mission then failed on "malformed XML" without the scenario path).
  for (auto [key, dir] : {std::pair{"robot", "robot"}, {"catalog", "parts"}, {"tree", "trees"}}) {
    std::string m = loadEdited([&](nlohmann::json& d) { d[key] = dir; });
    EXPECT_TRUE(refusedAt(m, std::string("/") + key));
    EXPECT_NE(m.find("not a regular file"), std::string::npos) << m;
    EXPECT_NE(m.find("is a directory"), std::string::npos) << m;
  }
}

// A layout of the user's own, outside the project: its tree beside it, the robot and the
// catalogue from the project's assets/ (they used to resolve against the file's grandparent).
TEST(ScenarioPaths, ALayoutOutsideAssetsFindsItsOwnTreeThenTheProjectsFiles) {
  namespace fs = std::filesystem;
  const fs::path cell = fs::path(::testing::TempDir()) / ("cell_" + std::to_string(::getpid()));
  fs::create_directories(cell);
  const fs::path assets = fs::path(testing::sourceRoot()) / "assets";
  nlohmann::json doc = nlohmann::json::parse(std::ifstream(assets / "scenarios/case_a.json"));
  doc["tree"] = "my_tree.xml";
  fs::copy_file(assets / "trees/sort_battery.xml", cell / "my_tree.xml",
                fs::copy_options::overwrite_existing);
  std::ofstream(cell / "my_layout.json") << doc.dump(2);
  const Scenario scenario = loadScenario((cell / "my_layout.json").string(), assets.string());
  EXPECT_EQ(fs::path(scenario.tree_file), cell / "my_tree.xml");
  EXPECT_EQ(fs::path(scenario.robot_file), assets / "robot/kmr_iiwa.json");
  EXPECT_EQ(fs::path(scenario.catalog_file), assets / "parts/catalog.json");

  // Found in neither place: the error names the field and both folders.
  doc["tree"] = "no_such_tree.xml";
  std::ofstream(cell / "my_layout.json") << doc.dump(2);
  try {
    loadScenario((cell / "my_layout.json").string(), assets.string());
    ADD_FAILURE() << "a missing tree loaded";
  } catch (const ScenarioError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind((cell / "my_layout.json").string() + ": /tree: file not found", 0), 0u) << m;
    EXPECT_NE(m.find(cell.string() + ")"), std::string::npos) << m;
    EXPECT_NE(m.find(assets.string()), std::string::npos) << m;
  }
  fs::remove_all(cell);
}

TEST(ScenarioHostileInput, TreeThatIsADeviceOrHugeIsRefused) {
  // /dev/zero was accepted; the behaviour tree factory then read it until std::bad_alloc.
  std::string m1 = loadEdited([](nlohmann::json& d) { d["tree"] = "/dev/zero"; });
  EXPECT_TRUE(refusedAt(m1, "/tree"));
  EXPECT_NE(m1.find("not a regular file: /dev/zero"), std::string::npos) << m1;
  // A sparse file beyond the 16 MiB limit (no disk used).
  std::string big = ::testing::TempDir() + "huge_tree_" + std::to_string(::getpid()) + ".xml";
  std::ofstream(big) << "<root/>";
  std::filesystem::resize_file(big, (std::uintmax_t{16} << 20) + 1);
  std::string m2 = loadEdited([&](nlohmann::json& d) { d["tree"] = big; });
  std::filesystem::remove(big);
  EXPECT_TRUE(refusedAt(m2, "/tree"));
  EXPECT_NE(m2.find("file too large"), std::string::npos) << m2;
}

TEST(ScenarioHostileInput, WorkspaceLargerThanTheRobotCanServeIsRefused) {
  // A 1e4 m workspace loaded; building the occupancy map then ended in std::bad_alloc.
  std::string m1 = loadEdited([](nlohmann::json& d) {
    d["workspace"]["min_m"] = {-5000.0, -5000.0};
    d["workspace"]["max_m"] = {5000.0, 5000.0};
  });
  EXPECT_TRUE(refusedAt(m1, "/workspace/min_m/0"));
  EXPECT_NE(m1.find("[-50, 50]"), std::string::npos) << m1;
  std::string m2 = loadEdited([](nlohmann::json& d) {
    d["workspace"]["min_m"] = {-30.0, -3.5};
    d["workspace"]["max_m"] = {30.0, 3.5};
  });
  EXPECT_TRUE(refusedAt(m2, "/workspace"));
  EXPECT_NE(m2.find("at most 50 m a side"), std::string::npos) << m2;
  // 50 m is still served.
  EXPECT_EQ(loadEdited([](nlohmann::json& d) {
              d["workspace"]["min_m"] = {-25.0, -25.0};
              d["workspace"]["max_m"] = {25.0, 25.0};
            }),
            "");
  // The tray and the table: at most 10 m a side.
  std::string m3 = loadEdited([](nlohmann::json& d) { d["tray"]["outer_size_m"] = {1e4, 1.2}; });
  EXPECT_TRUE(refusedAt(m3, "/tray/outer_size_m/0"));
}

TEST(ScenarioHostileInput, BinWallsThickerThanHalfTheBinAreRefused) {
  // Accepted: a 0.7 x 0.5 m bin with 0.3 m walls has no inside.
  std::string m = loadEdited([](nlohmann::json& d) { d["bins"][0]["wall_thickness_m"] = 0.3; });
  EXPECT_TRUE(refusedAt(m, "/bins/0/wall_thickness_m"));
  EXPECT_NE(m.find("thinner than half the bin"), std::string::npos) << m;
  std::string m2 = loadEdited([](nlohmann::json& d) { d["bins"][1]["floor_thickness_m"] = 0.6; });
  EXPECT_TRUE(refusedAt(m2, "/bins/1/floor_thickness_m"));
}

TEST(ScenarioHostileInput, NegativeTableSizeIsRefused) {
  // Accepted: the footprint check took the larger of the table and the tray.
  std::string m = loadEdited([](nlohmann::json& d) { d["tray"]["table_size_m"] = {-2.2, 1.2}; });
  EXPECT_TRUE(refusedAt(m, "/tray/table_size_m/0"));
  EXPECT_NE(m.find("expected a positive number"), std::string::npos) << m;
}

TEST(ScenarioHostileInput, HugeWallsAndBoxesAreRefused) {
  // A 1e308 m wall loaded; the run then failed in OccupancyMapBuilder without file or path.
  std::string m1 =
      loadEdited([](nlohmann::json& d) { d["workspace"]["wall_thickness_m"] = 1e308; });
  EXPECT_TRUE(refusedAt(m1, "/workspace/wall_thickness_m"));
  EXPECT_NE(m1.find("at most 1, got 1e+308"), std::string::npos) << m1;
  std::string m2 = loadEdited([](nlohmann::json& d) { d["workspace"]["wall_height_m"] = 1e308; });
  EXPECT_TRUE(refusedAt(m2, "/workspace/wall_height_m"));
  std::string m3 =
      loadEdited([](nlohmann::json& d) { d["static_bodies"][0]["boxes"][0]["size_m"][2] = 1e308; });
  EXPECT_TRUE(refusedAt(m3, "/static_bodies/0/boxes/0/size_m/2"));
  std::string m4 = loadEdited([](nlohmann::json& d) { d["bins"][2]["size_m"][2] = 1e308; });
  EXPECT_TRUE(refusedAt(m4, "/bins/2/size_m/2"));
}

TEST(ScenarioHostileInput, AttemptsAreBoundedTo1Through100) {
  // 2^63 was narrowed by get<int>() to 0 ("expected at least 1"); 2^32 + 1 became 1 and loaded.
  for (std::uint64_t n : {std::uint64_t{1} << 63, (std::uint64_t{1} << 32) + 1,
                          std::uint64_t{2147483648u}, std::uint64_t{101}}) {
    std::string m =
        loadEdited([&](nlohmann::json& d) { d["collection_order"][1]["n_attempts"] = n; });
    EXPECT_TRUE(refusedAt(m, "/collection_order/1/n_attempts"));
    EXPECT_NE(m.find("expected an integer in [1, 100], got " + std::to_string(n)),
              std::string::npos)
        << m;
  }
  std::string m0 =
      loadEdited([](nlohmann::json& d) { d["collection_order"][1]["n_attempts"] = -5; });
  EXPECT_TRUE(refusedAt(m0, "/collection_order/1/n_attempts"));
  EXPECT_EQ(loadEdited([](nlohmann::json& d) { d["collection_order"][1]["n_attempts"] = 100; }),
            "");
}

TEST(ScenarioHostileInput, CatalogueBoxBeyondTwoMetresIsRefused) {
  // Accepted: a 1e308 m part box gave an infinite mass and a NaN inertia.
  nlohmann::json cat;
  std::ifstream(testing::sourceRoot() + "/assets/parts/catalog.json") >> cat;
  cat["classes"]["l_bracket"]["boxes"][1]["size_m"][0] = 1e308;
  std::string cat_path = ::testing::TempDir() + "catalog_" + std::to_string(::getpid()) + ".json";
  std::ofstream(cat_path) << cat.dump(1);
  std::string m = loadEdited([&](nlohmann::json& d) { d["catalog"] = cat_path; });
  std::filesystem::remove(cat_path);
  EXPECT_EQ(m.rfind(cat_path + ": /classes/l_bracket/boxes/1/size_m/0: ", 0), 0u) << m;
}

TEST(ScenarioHostileInput, RobotWhoseUrdfIsADirectoryIsRefused) {
  // urdfdom was handed a directory; the error named neither the robot JSON nor /urdf.
  nlohmann::json robot;
  std::ifstream(testing::sourceRoot() + "/assets/robot/kmr_iiwa.json") >> robot;
  robot["urdf"] = testing::sourceRoot() + "/assets/robot";
  std::string robot_path = ::testing::TempDir() + "robot_" + std::to_string(::getpid()) + ".json";
  std::ofstream(robot_path) << robot.dump(1);
  std::string m = loadEdited([&](nlohmann::json& d) { d["robot"] = robot_path; });
  std::filesystem::remove(robot_path);
  EXPECT_EQ(m.rfind(robot_path + ": /urdf: not a regular file", 0), 0u) << m;
}

}  // namespace
}  // namespace evb::sim
