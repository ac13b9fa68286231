// Computed view points, viewing configuration, candidate base poses and place poses: on the shipped
// layouts with the hand-written poses taken out, on a moved and a shorter tray, and the errors of
// workstations the robot cannot serve.
#include "planning/cell_poses.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "planning/arm_types.h"
#include "planning/kinematics.h"

namespace evb::planning {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string sourceRoot() { return EVB_SOURCE_ROOT; }
std::string assetsDir() { return sourceRoot() + "/assets"; }

json shipped(const std::string& name) {
  std::ifstream in(sourceRoot() + "/assets/scenarios/" + name + ".json");
  return json::parse(in);
}

// The layout without any hand-written pose: what a user with a new workstation writes.
json withoutPoses(json doc) {
  doc.erase("view_points");
  doc.erase("candidate_base_poses");
  doc.erase("look_at_table_rad");
  for (json& bin : doc["bins"]) bin.erase("place_pose");
  return doc;
}

// A scenario file in a folder of its own (outside assets/: robot, catalogue and tree resolve
// against the project's assets).
std::string writeScenario(const json& doc, const std::string& tag) {
  const fs::path dir =
      fs::temp_directory_path() / ("evb-cell-poses-" + std::to_string(::getpid()) + "-" + tag);
  fs::create_directories(dir);
  const fs::path file = dir / "layout.json";
  std::ofstream(file) << doc.dump(1);
  return file.string();
}

struct Loaded {
  sim::Scenario scenario;
  CellPosesSummary summary;
};

Loaded loadComputed(const json& doc, const std::string& tag) {
  Loaded out;
  out.scenario = loadCompleteScenario(writeScenario(doc, tag), assetsDir(), &out.summary);
  return out;
}

sim::RobotModel robotOf(const sim::Scenario& s) { return sim::RobotModel::load(s.robot_file); }

TEST(CellPoses, ShippedLayoutWithoutPosesGetsTheHandWrittenCandidatesAndPlacePoses) {
  const sim::Scenario hand = sim::loadScenario(sim::scenarioPath("case_a", sourceRoot()));
  const Loaded computed = loadComputed(withoutPoses(shipped("case_a")), "case-a");
  EXPECT_TRUE(computed.summary.view_points);
  EXPECT_TRUE(computed.summary.look_at_table);
  EXPECT_TRUE(computed.summary.candidate_base_poses);
  EXPECT_EQ(computed.summary.place_poses.size(), 4u);
  // How long computing them takes is a benchmark's figure, not this test's (`scripts/
  // generated-layouts` prints it over 500 layouts): under the sanitizers it takes 2.5 s.
  EXPECT_GT(computed.summary.wall_time_s, 0.0);

  // The hand-written candidates were placed by the same rule: every 0.25 m of shoulder along
  // each long side, 10 cm clear of the table.
  for (const auto& [id, pose] : hand.candidate_base_poses) {
    if (id.rfind("place_", 0) == 0) continue;  // below
    const auto it = computed.scenario.candidate_base_poses.find(id);
    ASSERT_NE(it, computed.scenario.candidate_base_poses.end()) << id;
    EXPECT_NEAR(it->second.pose.x, pose.pose.x, 1e-3) << id;
    EXPECT_NEAR(it->second.pose.y, pose.pose.y, 1e-3) << id;
    EXPECT_NEAR(std::remainder(it->second.pose.yaw - pose.pose.yaw, 2 * M_PI), 0.0, 1e-6) << id;
    EXPECT_EQ(it->second.side, pose.side) << id;
  }
  EXPECT_EQ(computed.scenario.candidate_base_poses.size(), hand.candidate_base_poses.size());
  // Each bin's place pose: beside one of its faces, the base's arm side towards it, the shoulder
  // level with its centre and within reach, the footprint free.
  const sim::RobotModel model = robotOf(computed.scenario);
  const Eigen::Vector3d p_B_shoulder =
      model.framePoseInBase("iiwa_link_2", model.armHome()).translation();
  for (const sim::BinSpec& bin : computed.scenario.bins) {
    EXPECT_EQ(bin.place_pose_id, "place_" + std::string(sim::toString(bin.part_class)));
    const sim::Pose2 pose = computed.scenario.candidate_base_poses.at(bin.place_pose_id).pose;
    EXPECT_EQ(computed.scenario.baseFootprintProblem(pose, model.footprint_m()), "") << bin.id;
    const Eigen::Vector2d shoulder =
        Eigen::Vector2d(pose.x, pose.y) + Eigen::Rotation2Dd(pose.yaw) * p_B_shoulder.head<2>();
    const Eigen::Vector2d to_bin = Eigen::Vector2d(bin.pose.x, bin.pose.y) - shoulder;
    EXPECT_LT(to_bin.norm(), 0.85) << bin.id;
    // The arm side (base -y) faces the bin.
    const Eigen::Vector2d minus_y = Eigen::Rotation2Dd(pose.yaw) * Eigen::Vector2d(0, -1);
    EXPECT_GT(minus_y.dot(to_bin.normalized()), 0.99) << bin.id;
  }
  // The faces towards the table leave no room to back away: the hand-written poses' faces.
  for (const sim::BinSpec& bin : computed.scenario.bins) {
    const sim::Pose2 c = computed.scenario.candidate_base_poses.at(bin.place_pose_id).pose;
    const sim::Pose2 h = hand.candidate_base_poses.at(bin.place_pose_id).pose;
    EXPECT_NEAR(c.x, h.x, 1e-3) << bin.id;
    EXPECT_NEAR(c.y, h.y, 1e-3) << bin.id;
  }

  // The camera at the computed LookAtTable looks straight down from 0.84 m over its side.
  const sim::RobotModel robot = robotOf(computed.scenario);
  const Kinematics kinematics(robot);
  const Eigen::Isometry3d X_BC =
      kinematics.cameraPose(sim::toArmConfig(computed.scenario.look_at_table_rad));
  EXPECT_NEAR(X_BC.translation().z(), 0.55 + 0.84, 1e-3);
  EXPECT_GT(-X_BC.linear().col(2).z(), std::cos(3.0 * M_PI / 180.0));
  EXPECT_EQ(computed.scenario.view_points.size(), hand.view_points.size());
}

TEST(CellPoses, ComputedViewPointsCoverEveryCellOfTheTrayFloor) {
  for (const std::string name : {"case_a", "case_b", "mini"}) {
    const Loaded computed = loadComputed(withoutPoses(shipped(name)), name);
    const sim::Scenario& s = computed.scenario;
    const std::vector<ViewFootprint> footprints = viewFootprints(s, robotOf(s));
    const Eigen::Vector2d half = s.tray.innerHalfSize();
    for (double x = -half.x() + 0.01; x < half.x(); x += 0.02) {
      for (double y = -half.y() + 0.01; y < half.y(); y += 0.02) {
        const Eigen::Vector2d p = s.tray.center_m + Eigen::Vector2d(x, y);
        bool seen = false;
        for (const ViewFootprint& f : footprints) seen = seen || f.contains(p);
        EXPECT_TRUE(seen) << name << ": (" << p.x() << ", " << p.y() << ") unseen";
      }
    }
  }
}

TEST(CellPoses, EveryShippedPartIsVisibleAndReachableFromComputedPoses) {
  for (const std::string name : {"case_a", "case_b", "mini"}) {
    const Loaded computed = loadComputed(withoutPoses(shipped(name)), name);
    const sim::Scenario& s = computed.scenario;
    EXPECT_NO_THROW(checkPartsReachable(s, robotOf(s), sim::PartCatalog::load(s.catalog_file)))
        << name;
  }
}

TEST(CellPoses, HandWrittenPosesWin) {
  json doc = shipped("case_a");
  doc.erase("candidate_base_poses");  // keep the view points and the viewing configuration
  for (json& bin : doc["bins"]) bin.erase("place_pose");
  const Loaded computed = loadComputed(doc, "partial");
  EXPECT_FALSE(computed.summary.view_points);
  EXPECT_FALSE(computed.summary.look_at_table);
  EXPECT_TRUE(computed.summary.candidate_base_poses);
  const sim::Scenario hand = sim::loadScenario(sim::scenarioPath("case_a", sourceRoot()));
  EXPECT_EQ(computed.scenario.look_at_table_rad, hand.look_at_table_rad);
  ASSERT_EQ(computed.scenario.view_points.size(), hand.view_points.size());
  for (const auto& [id, view] : hand.view_points) {
    EXPECT_EQ(computed.scenario.view_points.at(id).pose.x, view.pose.x);
  }
}

// A 1.6 m tray moved 0.5 m along x and 0.3 m along y, its KR500s beside it: a new user's
// workstation, with nothing re-derived by hand.
TEST(CellPoses, MovedShorterTrayNeedsNoHandWrittenPose) {
  json doc = withoutPoses(shipped("mini"));
  doc["tray"]["center_m"] = {0.5, 0.3};
  doc["tray"]["outer_size_m"] = {1.6, 1.2};
  doc["tray"]["table_size_m"] = {1.6, 1.2};
  doc["static_bodies"][0]["boxes"][0]["center_m"] = {0.5 - 0.8 - 0.75, 0.3, 1.0};
  doc["static_bodies"][1]["boxes"][0]["center_m"] = {0.5 + 0.8 + 0.75, 0.3, 1.0};
  // The parts moved with the tray, kept inside its shorter floor.
  for (json& part : doc["parts"]) {
    const double x = part["pose"]["x"].get<double>();
    part["pose"]["x"] = 0.5 + 0.7 * x;
    part["pose"]["y"] = part["pose"]["y"].get<double>() + 0.3;
  }
  const Loaded computed = loadComputed(doc, "moved");
  const sim::Scenario& s = computed.scenario;
  EXPECT_NO_THROW(checkPartsReachable(s, robotOf(s), sim::PartCatalog::load(s.catalog_file)));
  for (const auto& [id, view] : s.view_points) {
    EXPECT_NEAR(std::abs(view.pose.y - 0.3), 1.015, 1e-3) << id;
  }
  // Fewer candidates along a shorter side, all beside the moved table.
  EXPECT_LT(s.candidate_base_poses.size(), 22u);
  for (const auto& [id, c] : s.candidate_base_poses) {
    if (id.rfind("place_", 0) == 0) continue;
    EXPECT_NEAR(std::abs(c.pose.y - 0.3), 1.015, 1e-3) << id;
    EXPECT_LT(std::abs(c.pose.x - 0.5), 0.8 + 0.4) << id;
  }
}

TEST(CellPoses, TooWideATrayNamesTheTraySize) {
  json doc = withoutPoses(shipped("mini"));
  doc["tray"]["outer_size_m"] = {2.2, 1.6};
  doc["tray"]["table_size_m"] = {2.2, 1.6};
  try {
    loadComputed(doc, "wide");
    FAIL() << "a 1.6 m wide tray was accepted";
  } catch (const sim::ScenarioError& e) {
    EXPECT_EQ(e.where(), "/tray/outer_size_m");
    EXPECT_NE(std::string(e.what()).find("too wide"), std::string::npos) << e.what();
  }
}

TEST(CellPoses, ABinWithoutRoomBesideItNamesTheBin) {
  json doc = withoutPoses(shipped("mini"));
  // Boxed in: walls of furniture on its free sides, the workspace wall behind it.
  doc["bins"][0]["pose"] = {{"x", -3.9}, {"y", 3.1}, {"yaw_deg", 0.0}};
  doc["static_bodies"].push_back(
      {{"name", "shelf"},
       {"color", {0.5, 0.5, 0.5}},
       {"boxes",
        {{{"center_m", {-3.9, 2.5, 0.5}}, {"size_m", {1.2, 0.3, 1.0}}},
         {{"center_m", {-3.2, 3.1, 0.5}}, {"size_m", {0.3, 1.0, 1.0}}}}}});
  try {
    loadComputed(doc, "boxed");
    FAIL() << "a boxed-in bin was accepted";
  } catch (const sim::ScenarioError& e) {
    EXPECT_EQ(e.where(), "/bins/0/pose");
    EXPECT_NE(std::string(e.what()).find(doc["bins"][0]["id"].get<std::string>()),
              std::string::npos)
        << e.what();
  }
}

TEST(CellPoses, APartAcrossTheMiddleThatNoImageShowsWholeIsNamed) {
  json doc = withoutPoses(shipped("mini"));
  ASSERT_EQ(doc["parts"][0]["class"], "cover_plate_a");
  doc["parts"][0]["pose"]["y"] = 0.0;  // 0.5 m across the centre line: half in each side's band
  doc["parts"][0]["pose"]["x"] = -0.85;
  try {
    loadComputed(doc, "middle");
    FAIL() << "a part no image shows whole was accepted";
  } catch (const sim::ScenarioError& e) {
    EXPECT_EQ(e.where(), "/parts/0/pose");
    EXPECT_NE(std::string(e.what()).find("seen whole from no view point"), std::string::npos)
        << e.what();
  }
}

TEST(CellPoses, APartOutOfReachIsNamed) {
  json doc = withoutPoses(shipped("mini"));
  const Loaded computed = loadComputed(doc, "reach");
  sim::Scenario s = computed.scenario;
  // Take away every candidate near the first part: it is then reachable from none.
  const Eigen::Vector2d p = s.parts[0].X_WO.translation().head<2>();
  for (auto it = s.candidate_base_poses.begin(); it != s.candidate_base_poses.end();) {
    const bool near = std::hypot(it->second.pose.x - p.x(), it->second.pose.y - p.y()) < 2.0;
    it = near ? s.candidate_base_poses.erase(it) : std::next(it);
  }
  try {
    checkPartsReachable(s, robotOf(s), sim::PartCatalog::load(s.catalog_file));
    FAIL() << "an unreachable part was accepted";
  } catch (const sim::ScenarioError& e) {
    EXPECT_EQ(e.where(), "/parts/0/pose");
    EXPECT_NE(std::string(e.what()).find(s.parts[0].id), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace evb::planning
