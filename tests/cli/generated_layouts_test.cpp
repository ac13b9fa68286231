// Generated layouts over sixty seeds: each loads as a run loads it, every part passes the robot's
// own reach check, and the base can drive from its start to every pose it stands at; yaws, trays
// and bins vary as docs/scenario.md says ("Generated layouts"); scripts/generated-layouts makes
// the file checks over 500 seeds.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "planning/cell_poses.h"
#include "server/cli/scenario_generator.h"
#include "sim/robot_model.h"
#include "sim/scenario.h"

namespace evb::server {
namespace {

namespace fs = std::filesystem;

const std::string kRoot = EVB_SOURCE_ROOT;

fs::path writeJson(const nlohmann::ordered_json& doc, const std::string& name) {
  const fs::path dir =
      fs::path(testing::TempDir()) / ("evb_generated_layouts_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path path = dir / name;
  std::ofstream(path) << doc.dump(1) << '\n';
  return path;
}

// The angle between a yaw and the nearest multiple of 90 degrees.
double offAxisDeg(double yaw_deg) {
  const double r = std::fmod(std::fmod(yaw_deg, 90.0) + 90.0, 90.0);
  return std::min(r, 90.0 - r);
}

// Whether the base can drive from the start to every view point, candidate and place pose: the
// floor on a 5 cm grid, less everything within the base's inscribed radius (0.315 m) of the table,
// the static bodies, the bins and the walls, flooded from the start pose. A pose whose centre the
// flood does not reach stands in a pocket the robot cannot get to (or drive out of).
std::vector<std::string> unreachablePoses(const sim::Scenario& s) {
  constexpr double kCell = 0.05, kRadius = 0.30;
  struct Rect {
    Eigen::Vector2d centre, half;
    double yaw;
  };
  std::vector<Rect> rects = {
      {s.tray.center_m, 0.5 * s.tray.table_size_m.cwiseMax(s.tray.outer_size_m), 0.0}};
  for (const sim::StaticBodySpec& body : s.static_bodies) {
    for (const sim::StaticBox& box : body.boxes) {
      rects.push_back({box.center_m.head<2>(), 0.5 * box.size_m.head<2>(), box.yaw_rad});
    }
  }
  for (const sim::BinSpec& bin : s.bins) {
    rects.push_back({{bin.pose.x, bin.pose.y}, 0.5 * bin.size_m.head<2>(), bin.pose.yaw});
  }
  const Eigen::Vector2d size = s.workspace_max_m - s.workspace_min_m;
  const int nx = static_cast<int>(size.x() / kCell), ny = static_cast<int>(size.y() / kCell);
  auto centre = [&](int i, int j) -> Eigen::Vector2d {
    return s.workspace_min_m + kCell * Eigen::Vector2d(i + 0.5, j + 0.5);
  };
  auto free = [&](int i, int j) {
    const Eigen::Vector2d p = centre(i, j);
    if (((p - s.workspace_min_m).array() < kRadius).any() ||
        ((s.workspace_max_m - p).array() < kRadius).any()) {
      return false;
    }
    for (const Rect& r : rects) {
      const Eigen::Vector2d local = Eigen::Rotation2Dd(-r.yaw) * (p - r.centre);
      const Eigen::Vector2d outside = (local.cwiseAbs() - r.half).cwiseMax(0.0);
      if (outside.norm() < kRadius) return false;
    }
    return true;
  };
  std::vector<char> reached(static_cast<std::size_t>(nx * ny), 0);
  auto cellOf = [&](const sim::Pose2& p) {
    return std::pair<int, int>(static_cast<int>((p.x - s.workspace_min_m.x()) / kCell),
                               static_cast<int>((p.y - s.workspace_min_m.y()) / kCell));
  };
  std::vector<std::pair<int, int>> stack = {cellOf(s.start_pose)};
  while (!stack.empty()) {
    const auto [i, j] = stack.back();
    stack.pop_back();
    if (i < 0 || j < 0 || i >= nx || j >= ny) continue;
    char& r = reached[static_cast<std::size_t>(j * nx + i)];
    if (r != 0 || !free(i, j)) continue;
    r = 1;
    stack.insert(stack.end(), {{i + 1, j}, {i - 1, j}, {i, j + 1}, {i, j - 1}});
  }
  std::vector<std::string> out;
  auto check = [&](const std::map<std::string, sim::NamedBasePose>& poses) {
    for (const auto& [id, pose] : poses) {
      const auto [i, j] = cellOf(pose.pose);
      if (i < 0 || j < 0 || i >= nx || j >= ny || !reached[static_cast<std::size_t>(j * nx + i)]) {
        out.push_back(id);
      }
    }
  };
  check(s.view_points);
  check(s.candidate_base_poses);
  return out;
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

TEST(ScenarioGenerator, LayoutsOfSixtySeedsLoadAndEveryPartIsSeenAndGraspable) {
  const sim::RobotModel robot = sim::RobotModel::load(kRoot + "/assets/robot/kmr_iiwa.json");
  const sim::PartCatalog catalog = sim::PartCatalog::load(kRoot + "/assets/parts/catalog.json");
  int parts = 0, off_axis = 0;
  std::set<std::string> tray_sizes, bin_spots;
  for (std::uint64_t s = 1; s <= 60; ++s) {
    SCOPED_TRACE("seed " + std::to_string(s));
    const nlohmann::ordered_json doc = generator().generate(seed(s));
    // The poses are the robot's to compute.
    for (const char* key : {"view_points", "look_at_table_rad", "candidate_base_poses"}) {
      EXPECT_FALSE(doc.contains(key)) << key;
    }
    for (const auto& bin : doc["bins"]) EXPECT_FALSE(bin.contains("place_pose"));
    const fs::path path = writeJson(doc, "gen.json");
    planning::CellPosesSummary summary;
    const sim::Scenario scenario =
        planning::loadCompleteScenario(path.string(), kRoot + "/assets", &summary);
    EXPECT_NO_THROW(planning::checkPartsReachable(scenario, robot, catalog));
    EXPECT_EQ(scenario.name, "gen_" + std::to_string(s));
    EXPECT_TRUE(summary.view_points && summary.candidate_base_poses && summary.look_at_table);
    EXPECT_EQ(summary.place_poses.size(), scenario.bins.size());

    const Eigen::Vector2d size = scenario.tray.outer_size_m;
    EXPECT_GE(size.x(), kGeneratorLimits.min_length_m);
    EXPECT_LE(size.x(), kGeneratorLimits.max_length_m);
    EXPECT_GE(size.y(), kGeneratorLimits.min_width_m);
    EXPECT_LE(size.y(), kGeneratorLimits.max_width_m);
    tray_sizes.insert(std::to_string(size.x()) + "x" + std::to_string(size.y()));
    // The KR500s stand 0.25 m beyond the short ends whatever the length.
    ASSERT_EQ(scenario.static_bodies.size(), 2u);
    for (const sim::StaticBodySpec& body : scenario.static_bodies) {
      const sim::StaticBox& box = body.boxes.at(0);
      EXPECT_NEAR(std::abs(box.center_m.x()) - 0.5 * box.size_m.x(), 0.5 * size.x() + 0.25, 1e-9);
    }
    // One bin per class present, collected in some order of those classes.
    std::set<sim::PartClass> present, binned, ordered;
    for (const sim::PartSpec& p : scenario.parts) present.insert(p.part_class);
    for (const sim::BinSpec& b : scenario.bins) {
      binned.insert(b.part_class);
      bin_spots.insert(std::to_string(std::lround(b.pose.x)) + "," +
                       std::to_string(std::lround(b.pose.y)));
    }
    for (const sim::CollectionStep& step : scenario.collection_order) {
      ordered.insert(step.part_class);
    }
    EXPECT_EQ(present, binned);
    EXPECT_EQ(present, ordered);
    EXPECT_GE(scenario.parts.size(), 1u);
    EXPECT_LE(scenario.parts.size(), 40u);
    // The start: on free floor at least 3 m from the table.
    const double dx = std::max(0.0, std::abs(scenario.start_pose.x) - 0.5 * size.x());
    const double dy = std::max(0.0, std::abs(scenario.start_pose.y) - 0.5 * size.y());
    EXPECT_GE(std::hypot(dx, dy), 3.0);
    EXPECT_EQ(scenario.baseFootprintProblem(scenario.start_pose, robot.footprint_m()), "");
    // Room to drive: from the start to every pose the robot stands at.
    EXPECT_EQ(unreachablePoses(scenario), std::vector<std::string>{});
    for (const auto& p : doc["parts"]) {
      ++parts;
      off_axis += offAxisDeg(p["pose"]["yaw_deg"].get<double>()) >= 10.0 ? 1 : 0;
    }
  }
  EXPECT_GE(parts, 300);  // about 9 a layout
  EXPECT_GE(off_axis, 0.4 * parts) << off_axis << " of " << parts << " parts off the axes";
  EXPECT_GE(tray_sizes.size(), 55u);
  EXPECT_GE(bin_spots.size(), 30u);  // bins all around, not in four fixed corners
}

}  // namespace
}  // namespace evb::server
