// Navigation in the real case-A world (Simbody base, Embree lasers, AMCL on the survey map): the
// robot drives the routes the mission drives, between the view points, the candidate poses by the
// table and the place poses by the bins, and must reach every goal.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/e2e/world_robot.h"

namespace evb::skills {
namespace {

struct Leg {
  std::string goal;
  double sim_time_s = 0.0;
  bool reached = false;
  std::string reason;
};

// Drives to `goal` for at most `limit_s` of sim time; the progress it ended with.
Progress driveTo(testing::WorldRobot& setup, const sim::Pose2& goal, double limit_s = 90.0) {
  setup.robot->startNavigation(goal);
  Progress p = Progress::running();
  const double t0 = setup.world->time();
  while (setup.world->time() - t0 < limit_s) {
    setup.trial->step(0.01);
    p = setup.robot->navigationProgress();
    if (p.state != Progress::State::kRunning) break;
  }
  return p;
}

// The mini layout without its hand-written poses, to be edited into a user's layout.
nlohmann::json miniWithoutPoses() {
  std::ifstream in(std::string(EVB_SOURCE_ROOT) + "/assets/scenarios/mini.json");
  nlohmann::json doc = nlohmann::json::parse(in);
  doc.erase("view_points");
  doc.erase("candidate_base_poses");
  doc.erase("look_at_table_rad");
  for (auto& bin : doc["bins"]) bin.erase("place_pose");
  return doc;
}

class WorldNavigation : public ::testing::Test {
 protected:
  WorldNavigation() : setup_("case_a", 3), world(setup_.world), robot(setup_.robot) {}

  Leg drive(const std::string& goal_id, double limit_s = 90.0) {
    Leg leg{goal_id, 0.0, false, {}};
    const auto goal = robot->namedBasePose(goal_id);
    if (!goal) {
      leg.reason = "unknown goal";
      return leg;
    }
    const double t0 = world->time();
    const Progress p = driveTo(setup_, *goal, limit_s);
    leg.reached = p.state == Progress::State::kSucceeded;
    if (p.state == Progress::State::kFailed) leg.reason = p.reason;
    leg.sim_time_s = world->time() - t0;
    if (!leg.reached && leg.reason.empty()) leg.reason = "still driving";
    if (leg.reached) {
      const sim::Pose2 truth = world->trueBasePose();
      const double err = std::hypot(truth.x - goal->x, truth.y - goal->y);
      EXPECT_LT(err, 0.10) << goal_id << ": the true pose is " << err << " m from the goal";
    }
    return leg;
  }

  void driveRoute(const std::vector<std::string>& route) {
    for (const std::string& goal : route) {
      const sim::Pose2 from = world->trueBasePose();
      const Leg leg = drive(goal);
      ASSERT_TRUE(leg.reached) << "from (" << from.x << ", " << from.y << ", " << from.yaw
                               << ") to " << goal << ": " << leg.reason << " after "
                               << leg.sim_time_s << " s";
      RecordProperty(goal, std::to_string(leg.sim_time_s));
    }
  }

  testing::WorldRobot setup_;
  sim::World* world;
  mission::KmrRobot* robot;
};

TEST_F(WorldNavigation, BottomSideAndItsBins) {
  driveRoute({"bottom_view_1", "place_cover_plate_a", "bottom_view_2", "place_cover_plate_a",
              "bottom_1", "place_battery_module", "bottom_view_4", "place_battery_module",
              "bottom_9", "place_cover_plate_a", "bottom_view_3"});
}

TEST_F(WorldNavigation, TopSideAndItsBinsAndAcross) {
  driveRoute({"top_view_1", "place_cover_plate_b", "top_view_4", "place_l_bracket", "top_1",
              "place_l_bracket", "top_9", "place_cover_plate_b", "top_view_2",
              "place_battery_module", "top_view_3", "place_cover_plate_a"});
}

// Where case A seed 1 once wedged the base: a front corner 2 cm from the cover plate A bin, the
// goal's yaw a turn into the bin away.
TEST_F(WorldNavigation, LeavesAPoseWedgedAgainstABin) {
  setup_.trial->teleportBase({-0.69, -1.66, -2.09});
  driveRoute({"bottom_view_1", "place_cover_plate_a", "bottom_view_1"});
}

// Near where case B seed 6 was left after dodging an obstacle with a plate A in the cup: beside
// the plate A bin, its place pose a turn away and no room to turn. A* finds no way whose poses
// all fit from this very pose ("no_feasible_yaw"), and the goal used to fail at once, every time.
// The base must back into room first.
TEST_F(WorldNavigation, BacksIntoRoomWhereNoPathStartsFromThePose) {
  setup_.trial->teleportBase({-0.89, -2.85, -0.10});
  driveRoute({"place_cover_plate_a"});
}

// A user's layout, as a generated one that lost its whole trial: a 2.65 x 1.06 m table, the
// plate A bin 1.2 m beside it, where the base cannot turn. The bin's face towards the slot is
// the nearest to the tray and the arm reaches the bin from it, but the base that drove in with a
// plate in the cup found no way to turn to its place pose, and every later part waited behind the
// plate. The computed place pose must be one the base drives to from the table, and back.
TEST(ComputedPlacePose, ABinBesideTheTableIsServedFromASideTheBaseDrivesTo) {
  nlohmann::json doc = miniWithoutPoses();
  doc["workspace"]["min_m"] = {-5.38, -3.34};
  doc["workspace"]["max_m"] = {5.67, 3.87};
  doc["start_pose"] = {{"x", -4.0}, {"y", 2.6}, {"yaw_deg", 50.0}};
  doc["tray"]["outer_size_m"] = {2.65, 1.06};
  doc["tray"]["table_size_m"] = {2.65, 1.06};
  doc["static_bodies"][0]["boxes"][0]["center_m"] = {-2.075, 0.0, 1.0};
  doc["static_bodies"][1]["boxes"][0]["center_m"] = {2.075, 0.0, 1.0};
  for (auto& bin : doc["bins"]) {
    if (bin["id"] == "bin_cover_plate_a") {
      bin["pose"] = {{"x", -0.76}, {"y", 2.07}, {"yaw_deg", 90.0}};
    } else if (bin["id"] == "bin_cover_plate_b") {
      bin["pose"] = {{"x", -4.54}, {"y", 0.38}, {"yaw_deg", 90.0}};
    } else if (bin["id"] == "bin_l_bracket") {
      bin["pose"] = {{"x", -3.94}, {"y", -2.6}, {"yaw_deg", 0.0}};
    }
  }
  doc["parts"] = nlohmann::json::array();
  const auto part = [&](const char* id, const char* part_class, double x, double y, double yaw) {
    doc["parts"].push_back(
        {{"id", id}, {"class", part_class}, {"pose", {{"x", x}, {"y", y}, {"yaw_deg", yaw}}}});
  };
  part("cover_plate_a_1", "cover_plate_a", -0.4486, 0.1211, 161.49);
  part("cover_plate_b_1", "cover_plate_b", -0.9254, 0.1889, 30.83);
  part("l_bracket_1", "l_bracket", 0.009, -0.0237, -90.25);
  auto& order = doc["collection_order"];
  for (std::size_t i = 0; i < order.size(); ++i) {
    if (order[i]["class"] == "battery_module") order.erase(i--);
  }
  const testing::LayoutFile file(doc, "slot-bin");

  testing::WorldRobot setup(file.path(), 1);
  const auto place = setup.robot->namedBasePose("place_cover_plate_a");
  ASSERT_TRUE(place);
  // From every table pose: the base comes to the bin from wherever it grasped the part.
  for (const NamedPose& from : setup.robot->candidateBasePoses()) {
    if (from.id.rfind("place_", 0) == 0) continue;
    setup.trial->teleportBase(from.pose);
    for (const auto& [goal, target] :
         {std::pair{"place_cover_plate_a", *place}, std::pair{from.id.c_str(), from.pose}}) {
      const Progress p = driveTo(setup, target);
      EXPECT_EQ(p.state, Progress::State::kSucceeded)
          << "from " << from.id << " to " << goal << " at (" << target.x << ", " << target.y << ", "
          << target.yaw << "): " << p.reason;
      if (p.state != Progress::State::kSucceeded) break;
    }
  }
}

// A table sized to the cm, as users' and generated layouts have it: its long edges at +-0.61 m
// lie inside a 5 cm cell of the survey map, and with AMCL on that map the estimate at the view
// points beside them was 2 cm off the true pose (the map's table one cell wider than the real
// one). On the 1 cm localisation map it must stay within 1 cm.
TEST(Localisation, StaysTrueBesideATableEdgeBetweenMapCells) {
  nlohmann::json doc = miniWithoutPoses();
  doc["tray"]["outer_size_m"] = {2.63, 1.22};
  doc["tray"]["table_size_m"] = {2.63, 1.22};
  doc["static_bodies"][0]["boxes"][0]["center_m"] = {-2.065, 0.0, 1.0};
  doc["static_bodies"][1]["boxes"][0]["center_m"] = {2.065, 0.0, 1.0};
  const testing::LayoutFile file(doc, "cm-table");

  testing::WorldRobot setup(file.path(), 1);
  std::vector<NamedPose> views = setup.robot->viewPoints(std::nullopt);
  ASSERT_FALSE(views.empty());
  for (const NamedPose& view : views) {
    const Progress p = driveTo(setup, view.pose);
    ASSERT_EQ(p.state, Progress::State::kSucceeded) << view.id << ": " << p.reason;
    const sim::Pose2 estimate = setup.robot->estimatedBasePose();
    const sim::Pose2 truth = setup.world->trueBasePose();
    EXPECT_LT(std::hypot(estimate.x - truth.x, estimate.y - truth.y), 0.01) << view.id;
    EXPECT_LT(std::abs(std::remainder(estimate.yaw - truth.yaw, 2 * M_PI)), 0.005) << view.id;
  }
}

}  // namespace
}  // namespace evb::skills
