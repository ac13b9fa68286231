// Navigation in the real case-A world (Simbody base, Embree lasers, AMCL on the survey map): the
// robot drives the routes the mission drives, between the view points, the candidate poses by the
// table and the place poses by the bins, and must reach every goal.
#include <gtest/gtest.h>

#include <cmath>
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
    robot->startNavigation(*goal);
    const double t0 = world->time();
    while (world->time() - t0 < limit_s) {
      setup_.trial->step(0.01);
      const Progress p = robot->navigationProgress();
      if (p.state == Progress::State::kSucceeded) {
        leg.reached = true;
        break;
      }
      if (p.state == Progress::State::kFailed) {
        leg.reason = p.reason;
        break;
      }
    }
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

}  // namespace
}  // namespace evb::skills
