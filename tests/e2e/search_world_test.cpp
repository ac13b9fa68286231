// Searching in the real case-A world: the robot's own depth images decide where it looks for a
// class and whether the operator is asked at all.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "tests/e2e/world_robot.h"

namespace evb::skills {
namespace {

sim::Pose2 viewPose(const sim::World& world, const std::string& id) {
  return world.scenario().view_points.at(id).pose;
}

std::set<std::string> ids(const std::vector<NamedPose>& poses) {
  std::set<std::string> out;
  for (const NamedPose& pose : poses) out.insert(pose.id);
  return out;
}

TEST(WorldSearch, OnlyWhatTheDepthImageShowsOfTheClassIsTriedAndTheRobotFindsItItself) {
  testing::WorldRobot setup("case_a", 1, /*arm_at_look_at_table=*/true);
  mission::KmrRobot& robot = *setup.robot;
  // Beside the five plates A: no bracket lies on this side of the tray.
  setup.trial->teleportBase(viewPose(*setup.world, "bottom_view_2"));
  setup.step(0.5);

  robot.startDetection(sim::PartClass::kLBracket, std::nullopt);
  const Progress bracket = robot.detectionProgress();
  EXPECT_EQ(bracket.state, Progress::State::kFailed);
  EXPECT_NE(bracket.reason.find("depth image shows nothing"), std::string::npos) << bracket.reason;
  EXPECT_EQ(robot.desk().requests(), 0);
  EXPECT_FALSE(robot.desk().request().has_value());

  // A plate A is in view: the robot initialises its tracker on it by itself, asking nobody.
  robot.startDetection(sim::PartClass::kCoverPlateA, std::nullopt);
  EXPECT_EQ(robot.detectionProgress().state, Progress::State::kSucceeded)
      << robot.detectionProgress().reason;
  EXPECT_EQ(robot.detection().part_class, sim::PartClass::kCoverPlateA);
  EXPECT_EQ(robot.desk().requests(), 0);
  EXPECT_EQ(robot.detectionDriver().selfInitialisations(), 1);
}

TEST(WorldSearch, ViewPointsGoFirstWhereTheDepthImagesShowedTheClass) {
  testing::WorldRobot setup("case_a", 1, /*arm_at_look_at_table=*/true);
  mission::KmrRobot& robot = *setup.robot;
  // Before any look, every view point is worth a look.
  EXPECT_EQ(robot.viewPoints(sim::PartClass::kBatteryModule).size(),
            setup.world->scenario().view_points.size());

  // One look from the top side, beside modules 5 and 6 (the search for brackets there
  // goes to the operator; it is cancelled).
  setup.trial->teleportBase(viewPose(*setup.world, "top_view_3"));
  setup.step(0.5);
  robot.startDetection(sim::PartClass::kLBracket, std::nullopt);
  robot.cancelDetection();

  const std::set<std::string> for_modules = ids(robot.viewPoints(sim::PartClass::kBatteryModule));
  EXPECT_TRUE(for_modules.count("top_view_3")) << "top_view_3 shows two modules whole";
  for (const std::string& id : for_modules) {
    EXPECT_EQ(id.rfind("top_", 0), 0U) << id << " was never seen to show a module";
  }
  // Plates A were not seen: the robot goes where it has not looked yet, the bottom side.
  const std::set<std::string> for_plates = ids(robot.viewPoints(sim::PartClass::kCoverPlateA));
  EXPECT_FALSE(for_plates.empty());
  EXPECT_FALSE(for_plates.count("top_view_3"));
}

// The mini layout with its bracket alone in the tray at (x, y).
nlohmann::json miniWithLoneBracket(double x, double y) {
  std::ifstream in(std::string(EVB_SOURCE_ROOT) + "/assets/scenarios/mini.json");
  nlohmann::json doc = nlohmann::json::parse(in);
  nlohmann::json bracket;
  for (const auto& part : doc["parts"]) {
    if (part["class"] == "l_bracket") bracket = part;
  }
  bracket["pose"] = {{"x", x}, {"y", y}, {"yaw_deg", 0.0}};
  doc["parts"] = nlohmann::json::array({bracket});
  doc["collection_order"] = {{{"class", "l_bracket"}, {"n_attempts", 3}}};
  return doc;
}

TEST(WorldSearch, APartTheImagesEdgeCutIsLookedAtNextFromTheViewPointSlidAlongItsSide) {
  // A bracket that top_view_4's image shows, but with its init points within the image's margin:
  // the search there fails, and the next view offered shows it whole.
  bool cut_seen = false;
  for (double x = 0.40; x <= 0.445 && !cut_seen; x += 0.005) {
    const testing::LayoutFile layout(miniWithLoneBracket(x, 0.3), "lone-bracket");
    testing::WorldRobot setup(layout.path(), 1, /*arm_at_look_at_table=*/true);
    mission::KmrRobot& robot = *setup.robot;
    setup.trial->teleportBase(viewPose(*setup.world, "top_view_4"));
    setup.step(0.5);
    robot.startDetection(sim::PartClass::kLBracket, std::nullopt);
    const Progress first = robot.detectionProgress();
    if (first.reason.find("cut by its edge") == std::string::npos) continue;
    cut_seen = true;
    SCOPED_TRACE("bracket at x = " + std::to_string(x));
    EXPECT_EQ(first.state, Progress::State::kFailed);

    const std::vector<NamedPose> next = robot.viewPoints(sim::PartClass::kLBracket);
    ASSERT_EQ(next.size(), 1U);
    EXPECT_NE(next.front().id.find("_slid"), std::string::npos) << next.front().id;
    EXPECT_NEAR(next.front().pose.y, 1.015, 1e-9) << "slid along the side, not off it";
    setup.trial->teleportBase(next.front().pose);
    setup.step(0.5);
    robot.startDetection(sim::PartClass::kLBracket, std::nullopt);
    ASSERT_EQ(robot.detectionProgress().state, Progress::State::kSucceeded)
        << robot.detectionProgress().reason;
    const Eigen::Vector3d found = robot.detection().X_WO.translation();
    EXPECT_LT(std::hypot(found.x() - x, found.y() - 0.3), 0.005);
    // Offered once: the next search of the class goes back to the view points.
    for (const NamedPose& view : robot.viewPoints(sim::PartClass::kLBracket)) {
      EXPECT_EQ(view.id.find("_slid"), std::string::npos) << view.id;
    }
  }
  EXPECT_TRUE(cut_seen) << "no bracket position left it at top_view_4's image edge";
}

}  // namespace
}  // namespace evb::skills
