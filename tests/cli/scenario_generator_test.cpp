// The layout generator (server/cli/scenario_generator.h) and `evbsort scenario`: generated files
// load as a run loads them and every part passes the robot's own reach check; yaws, counts and
// seeds behave as documented; bad input is refused naming the option.
#include "server/cli/scenario_generator.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

#include "planning/cell_poses.h"
#include "sim/robot_model.h"
#include "sim/scenario.h"

namespace evb::server {
namespace {

namespace fs = std::filesystem;

const std::string kRoot = EVB_SOURCE_ROOT;

fs::path tempDir() {
  const fs::path dir =
      fs::path(testing::TempDir()) / ("evb_scenario_gen_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir;
}

std::string readFile(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

fs::path writeJson(const nlohmann::ordered_json& doc, const std::string& name) {
  const fs::path path = tempDir() / name;
  std::ofstream(path) << doc.dump(1) << '\n';
  return path;
}

const ScenarioGenerator& generator() {
  static const ScenarioGenerator g(kRoot);
  return g;
}

GeneratorOptions seed(std::uint64_t s) {
  GeneratorOptions o;
  o.seed = s;
  return o;
}

TEST(ScenarioGenerator, SameSeedSameJsonOtherSeedOtherLayout) {
  const std::string a = generator().generate(seed(7)).dump();
  EXPECT_EQ(a, ScenarioGenerator(kRoot).generate(seed(7)).dump());
  EXPECT_NE(a, generator().generate(seed(8)).dump());
  // Written twice into one folder: the second keeps the first file.
  const fs::path dir = tempDir() / "layouts";
  const std::string path = writeGeneratedScenario(generator(), 7, dir.string(), false);
  EXPECT_EQ(path, (dir / "gen_7.json").string());
  EXPECT_EQ(readFile(path), nlohmann::ordered_json::parse(a).dump(1) + "\n");
  EXPECT_EQ(writeGeneratedScenario(generator(), 7, dir.string(), false), path);
}

TEST(ScenarioGenerator, ALayoutOfAnotherVersionInTheFolderIsKeptOrReplaced) {
  const fs::path dir = tempDir() / "other";
  fs::create_directories(dir);
  std::ofstream(dir / "gen_3.json") << "{}\n";
  // A campaign's: kept, and said so.
  bool kept = false;
  EXPECT_EQ(writeGeneratedScenario(generator(), 3, dir.string(), false, &kept),
            (dir / "gen_3.json").string());
  EXPECT_TRUE(kept);
  EXPECT_EQ(readFile(dir / "gen_3.json"), "{}\n");
  // A run's own scratch copy: replaced.
  writeGeneratedScenario(generator(), 3, dir.string(), true, &kept);
  EXPECT_FALSE(kept);
  EXPECT_EQ(nlohmann::json::parse(readFile(dir / "gen_3.json"))["name"], "gen_3");
  writeGeneratedScenario(generator(), 3, dir.string(), false, &kept);
  EXPECT_FALSE(kept);
}

TEST(ScenarioGenerator, ExplicitTrayAndCountsAreMet) {
  GeneratorOptions o = seed(13);
  o.tray_size_m = Eigen::Vector2d(2.2, 1.2);
  o.counts = PartCounts{3, 2, 6, 5};
  o.obstacles = true;
  const nlohmann::ordered_json doc = generator().generate(o);
  EXPECT_EQ(doc["tray"]["outer_size_m"], nlohmann::json::parse("[2.2, 1.2]"));
  std::map<std::string, int> per_class;
  for (const auto& p : doc["parts"]) ++per_class[p["class"].get<std::string>()];
  EXPECT_EQ(
      per_class,
      (std::map<std::string, int>{
          {"cover_plate_a", 3}, {"cover_plate_b", 2}, {"battery_module", 6}, {"l_bracket", 5}}));
  EXPECT_EQ(doc["bins"].size(), 4u);
  EXPECT_TRUE(doc["obstacle_policy"]["enabled"].get<bool>());
  EXPECT_EQ(doc["obstacle_policy"]["shapes"].size(), 2u);
  const fs::path path = writeJson(doc, "explicit.json");
  EXPECT_NO_THROW(planning::loadCompleteScenario(path.string(), kRoot + "/assets"));
  // A class left out has no bin and no place in the order.
  o.counts = PartCounts{0, 0, 0, 4};
  const nlohmann::ordered_json brackets = generator().generate(o);
  EXPECT_EQ(brackets["bins"].size(), 1u);
  EXPECT_EQ(brackets["collection_order"].size(), 1u);
  EXPECT_EQ(brackets["collection_order"][0]["class"], "l_bracket");
}

TEST(ScenarioGenerator, MorePartsThanFitNamesWhatDidNotFit) {
  GeneratorOptions o = seed(2);
  o.tray_size_m = Eigen::Vector2d(0.8, 0.9);
  o.counts = PartCounts{12, 0, 0, 0};
  try {
    generator().generate(o);
    FAIL() << "twelve cover plates fit a 0.8 x 0.9 m tray";
  } catch (const GeneratorError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("more parts than fit"), std::string::npos) << message;
    EXPECT_NE(message.find("cover_plate_a"), std::string::npos) << message;
    EXPECT_NE(message.find("--counts"), std::string::npos) << message;
  }
}

TEST(ScenarioGenerator, BadOptionsNameTheOption) {
  auto refused = [](auto parse, const std::string& text, const std::string& expected) {
    try {
      parse(text);
      ADD_FAILURE() << "'" << text << "' accepted";
    } catch (const GeneratorError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  const auto tray = [](const std::string& t) { return parseTraySize(t); };
  const auto counts = [](const std::string& t) { return parseCounts(t); };
  EXPECT_EQ(parseTraySize("2.2x1.2"), Eigen::Vector2d(2.2, 1.2));
  refused(tray, "2.2y1.2", "--tray '2.2y1.2': expected LENGTHxWIDTH");
  refused(tray, "2.2x", "--tray");
  refused(tray, "x1.2", "--tray");
  refused(tray, "nanx1.0", "--tray");
  refused(tray, "3.5x1.2", "the length must be 0.8 .. 3.0 m");
  refused(tray, "2.2x1.4", "the width must be");
  refused(tray, "2.2x0.6", "the width must be");
  EXPECT_EQ(parseCounts("5,3,8,7"), (PartCounts{5, 3, 8, 7}));
  refused(counts, "5,3,8", "--counts '5,3,8': expected four whole numbers");
  refused(counts, "5,3,8,7,1", "--counts");
  refused(counts, "5,-3,8,7", "--counts");
  refused(counts, "5,3.5,8,7", "--counts");
  refused(counts, "0,0,0,0", "0 parts in all; expected 1 .. 40");
  refused(counts, "20,20,1,0", "41 parts in all");
  EXPECT_EQ(generatedLayoutSeed("gen:17"), std::optional<std::uint64_t>(17));
  EXPECT_EQ(generatedLayoutSeed("case_a"), std::nullopt);
  for (const char* bad : {"gen:", "gen:x", "gen:1-3", "gen:-1"}) {
    EXPECT_THROW(generatedLayoutSeed(bad), GeneratorError) << bad;
  }
}

TEST(ScenarioGenerator, TrayLimitsAreWhereThePlannersServeTheTray) {
  const GeneratorLimits& l = kGeneratorLimits;
  for (double length : {l.min_length_m, l.max_length_m}) {
    for (double width : {l.min_width_m, l.max_width_m}) {
      const TrayCheck check = generator().checkTray(Eigen::Vector2d(length, width));
      EXPECT_EQ(check.problem, "") << length << " x " << width;
      // Each view point sees at least a cover plate A's long side across (0.5 m) within the 2 cm
      // margins.
      EXPECT_GE(check.band_depth_m, 0.54) << length << " x " << width;
    }
  }
  // Past the width limit the camera no longer covers the floor from the two sides; under it the
  // KR500s stand in the base's way.
  EXPECT_NE(generator().checkTray({2.2, 1.40}).problem.find("too wide"), std::string::npos);
  EXPECT_NE(generator().checkTray({2.2, 0.80}).problem.find("/view_points"), std::string::npos);
}

// ------------------------------------------------------------------ the command line

struct Result {
  int code = -1;
  std::string out;
  std::string err;
};

Result evbsort(const std::string& args) {
  const fs::path out = tempDir() / "stdout.txt", err = tempDir() / "stderr.txt";
  const std::string command = std::string(EVB_EVBSORT) + " --root " + kRoot + " " + args + " >" +
                              out.string() + " 2>" + err.string();
  const int status = std::system(command.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, readFile(out), readFile(err)};
}

TEST(ScenarioCommand, GenerateThenValidatePrintsTheSummary) {
  const fs::path file = tempDir() / "cli_gen_5.json";
  const Result gen = evbsort("scenario generate --seed 5 --out " + file.string());
  ASSERT_EQ(gen.code, 0) << gen.err;
  EXPECT_EQ(readFile(file), generator().generate(seed(5)).dump(1) + "\n");
  const Result check = evbsort("scenario validate " + file.string());
  ASSERT_EQ(check.code, 0) << check.err;
  for (const char* expected :
       {"scenario gen_5", "tray: ", "parts: ", "bins: ", "free floor: ", "computed: view_points ",
        "look_at_table_rad", "candidate_base_poses ", "place_poses ", "given: nothing"}) {
    EXPECT_NE(check.out.find(expected), std::string::npos) << expected << " in\n" << check.out;
  }
  const Result json = evbsort("scenario validate --json " + file.string());
  ASSERT_EQ(json.code, 0) << json.err;
  const nlohmann::json summary = nlohmann::json::parse(json.out);
  EXPECT_EQ(summary["name"], "gen_5");
  EXPECT_GT(summary["free_floor_m2"].get<double>(), 0.0);
  EXPECT_LT(summary["free_floor_m2"].get<double>(), summary["workspace_area_m2"].get<double>());
}

TEST(ScenarioCommand, ValidateAShippedFileSaysWhatItGives) {
  const Result check = evbsort("scenario validate case_b");
  ASSERT_EQ(check.code, 0) << check.err;
  EXPECT_NE(check.out.find("scenario case_b"), std::string::npos) << check.out;
  EXPECT_NE(check.out.find("parts: 23"), std::string::npos) << check.out;
  // The shipped table is 2.2 x 1.2 m: the free floor is the 9 x 7 m hall less the table
  // (2.64 m^2), two KR500s (2 m^2) and four 0.7 x 0.5 m bins (1.4 m^2).
  EXPECT_NE(check.out.find("free floor: 56.96 m^2 of the 63.00 m^2"), std::string::npos)
      << check.out;
}

TEST(ScenarioCommand, ValidateABrokenFileExitsNonZeroNamingThePart) {
  nlohmann::ordered_json doc = generator().generate(seed(9));
  // The first part pushed onto the second: the loader's overlap check.
  doc["parts"][0]["pose"] = doc["parts"][1]["pose"];
  const fs::path file = writeJson(doc, "broken.json");
  const Result check = evbsort("scenario validate " + file.string());
  EXPECT_NE(check.code, 0);
  EXPECT_NE(check.err.find("/parts/1/pose"), std::string::npos) << check.err;
  EXPECT_NE(check.err.find("overlaps"), std::string::npos) << check.err;
  // A part that the one hand-written view point does not see: the robot's own check.
  GeneratorOptions o = seed(9);
  o.tray_size_m = Eigen::Vector2d(2.2, 1.2);
  o.counts = PartCounts{0, 0, 0, 1};
  doc = generator().generate(o);
  doc["parts"][0]["pose"] = nlohmann::json::parse(R"({"x": 0.9, "y": -0.4, "yaw_deg": 0})");
  doc["view_points"] = nlohmann::json::parse(
      R"({"top_view_1": {"pose": {"x": -0.613, "y": 1.015, "yaw_deg": 0}, "side": "top"}})");
  const Result unseen = evbsort("scenario validate " + writeJson(doc, "unseen.json").string());
  EXPECT_NE(unseen.code, 0);
  EXPECT_NE(unseen.err.find("/parts/0/pose: part \"l_bracket_1\" is seen whole from no view"),
            std::string::npos)
      << unseen.err;
}

TEST(ScenarioCommand, BadGenerateOptionsAreRefusedByName) {
  const std::string out = " --out " + (tempDir() / "never.json").string();
  const Result tray = evbsort("scenario generate --seed 1 --tray 2.2by1.2" + out);
  EXPECT_NE(tray.code, 0);
  EXPECT_NE(tray.err.find("--tray '2.2by1.2'"), std::string::npos) << tray.err;
  const Result wide = evbsort("scenario generate --seed 1 --tray 2.2x2.0" + out);
  EXPECT_NE(wide.err.find("the width must be"), std::string::npos) << wide.err;
  const Result counts = evbsort("scenario generate --seed 1 --counts 1,2" + out);
  EXPECT_NE(counts.code, 0);
  EXPECT_NE(counts.err.find("--counts '1,2'"), std::string::npos) << counts.err;
  const Result many = evbsort("scenario generate --seed 1 --counts 30,0,0,11" + out);
  EXPECT_NE(many.err.find("41 parts in all"), std::string::npos) << many.err;
  EXPECT_FALSE(fs::exists(tempDir() / "never.json"));
}

}  // namespace
}  // namespace evb::server
