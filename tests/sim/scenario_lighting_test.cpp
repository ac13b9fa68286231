// A scenario's `lighting` object: the shipped workshop when absent, every field read into
// sim::Lighting, and every bad value refused with its JSON path.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "sim/scenario.h"
#include "tests/sim/world_test_util.h"

namespace evb::sim {
namespace {

std::string editedPath() {
  return ::testing::TempDir() + "lighting_scenario_" + std::to_string(::getpid()) + ".json";
}

// Loads case_a with `lighting` set to `json` (a JSON text); the error message, or "" and `out`.
std::string loadWithLighting(const std::string& json, Scenario* out = nullptr) {
  nlohmann::json doc;
  std::ifstream(scenarioPath("case_a", testing::sourceRoot())) >> doc;
  doc["lighting"] = nlohmann::json::parse(json);
  const std::string path = editedPath();
  std::ofstream(path) << doc.dump(1);
  try {
    Scenario s = loadScenario(path, testing::sourceRoot() + "/assets");
    if (out != nullptr) *out = s;
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

::testing::AssertionResult refusedAt(const std::string& message, const std::string& json_path) {
  const std::string prefix = editedPath() + ": " + json_path + ": ";
  if (message.rfind(prefix, 0) == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "expected \"" << prefix << "...\", got \"" << message << "\"";
}

TEST(ScenarioLighting, ShippedScenariosGetTheShadedWorkshop) {
  const Scenario& s = testing::assets("case_a").scenario;
  EXPECT_EQ(s.lighting.shading, Shading::kShaded);
  ASSERT_EQ(s.lighting.lights.size(), 2u);
  EXPECT_EQ(s.lighting.lights[0].kind, Light::Kind::kPoint);
  EXPECT_TRUE(s.lighting.lights[0].shadows);
  EXPECT_GT(s.lighting.lights[0].position_W.z(), s.tray.floor_top_z_m + 2.0);  // a ceiling lamp
  EXPECT_EQ(lightingProblem(s.lighting), "");
}

TEST(ScenarioLighting, EveryFieldIsRead) {
  Scenario s;
  ASSERT_EQ(loadWithLighting(R"({"shading": "flat", "exposure": 1.5, "ambient": 0.25,
      "lights": [{"kind": "directional", "direction": [0, 1, -1], "intensity": 0.5,
                  "shadows": true},
                 {"kind": "point", "position_m": [1, 2, 3.5], "intensity": 4}]})",
                             &s),
            "");
  EXPECT_EQ(s.lighting.shading, Shading::kFlat);
  EXPECT_DOUBLE_EQ(s.lighting.exposure, 1.5);
  EXPECT_DOUBLE_EQ(s.lighting.ambient, 0.25);
  ASSERT_EQ(s.lighting.lights.size(), 2u);
  EXPECT_EQ(s.lighting.lights[0].kind, Light::Kind::kDirectional);
  EXPECT_TRUE(s.lighting.lights[0].shadows);
  EXPECT_DOUBLE_EQ(s.lighting.lights[0].direction_W.y(), 1.0);
  EXPECT_EQ(s.lighting.lights[1].kind, Light::Kind::kPoint);
  EXPECT_FALSE(s.lighting.lights[1].shadows);
  EXPECT_DOUBLE_EQ(s.lighting.lights[1].position_W.z(), 3.5);
  EXPECT_DOUBLE_EQ(s.lighting.lights[1].intensity, 4.0);
  // Only the exposure given: the workshop's lights stay.
  ASSERT_EQ(loadWithLighting(R"({"exposure": 0.8})", &s), "");
  EXPECT_EQ(s.lighting.shading, Shading::kShaded);
  EXPECT_EQ(s.lighting.lights.size(), 2u);
  // No lights at all: ambient only.
  ASSERT_EQ(loadWithLighting(R"({"lights": []})", &s), "");
  EXPECT_TRUE(s.lighting.lights.empty());
}

TEST(ScenarioLighting, BadValuesAreRefusedAtTheirPath) {
  EXPECT_TRUE(refusedAt(loadWithLighting(R"({"shading": "phong"})"), "/lighting/shading"));
  EXPECT_TRUE(refusedAt(loadWithLighting(R"({"exposure": 0})"), "/lighting/exposure"));
  EXPECT_TRUE(refusedAt(loadWithLighting(R"({"exposure": 1000})"), "/lighting/exposure"));
  EXPECT_TRUE(refusedAt(loadWithLighting(R"({"ambient": -0.1})"), "/lighting/ambient"));
  EXPECT_TRUE(refusedAt(loadWithLighting(R"({"gamma": 2.2})"), "/lighting/gamma"));
  EXPECT_TRUE(refusedAt(loadWithLighting(R"({"lights": [{"kind": "spot", "intensity": 1}]})"),
                        "/lighting/lights/0/kind"));
  EXPECT_TRUE(refusedAt(
      loadWithLighting(
          R"({"lights": [{"kind": "point", "position_m": [0, 0, 500], "intensity": 1}]})"),
      "/lighting/lights/0/position_m/2"));
  EXPECT_TRUE(refusedAt(
      loadWithLighting(
          R"({"lights": [{"kind": "directional", "direction": [0, 0, 0], "intensity": 1}]})"),
      "/lighting/lights/0/direction"));
  EXPECT_TRUE(
      refusedAt(loadWithLighting(
                    R"({"lights": [{"kind": "point", "position_m": [0, 0, 3], "intensity": -1}]})"),
                "/lighting/lights/0/intensity"));
  EXPECT_TRUE(refusedAt(loadWithLighting(R"({"lights": [
      {"kind": "point", "position_m": [0, 0, 3], "intensity": 1, "shadows": true},
      {"kind": "point", "position_m": [1, 0, 3], "intensity": 1, "shadows": true}]})"),
                        "/lighting/lights/1/shadows"));
  EXPECT_TRUE(refusedAt(loadWithLighting(R"({"lights": [
      {"kind": "point", "position_m": [0, 0, 3], "intensity": 1},
      {"kind": "point", "position_m": [0, 0, 3], "intensity": 1},
      {"kind": "point", "position_m": [0, 0, 3], "intensity": 1},
      {"kind": "point", "position_m": [0, 0, 3], "intensity": 1},
      {"kind": "point", "position_m": [0, 0, 3], "intensity": 1}]})"),
                        "/lighting/lights"));
  EXPECT_TRUE(refusedAt(
      loadWithLighting(
          R"({"lights": [{"kind": "point", "position_m": [0, 0, 3], "intensity": 1, "shadows": "yes"}]})"),
      "/lighting/lights/0/shadows"));
}

}  // namespace
}  // namespace evb::sim
