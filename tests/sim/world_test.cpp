// The Simbody world: parts land in bins and on the floor, the vacuum rules, the base limits,
// determinism, obstacles and the scene geometry the sensors mirror.
#include "sim/world.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>

#include "sim/scoring.h"
#include "tests/sim/world_test_util.h"

namespace evb::sim {
namespace {

using testing::makeWorld;
using testing::poseAt;

PartLocation locationOf(const World& w, const std::string& id) {
  for (const PartScore& s : scoreParts(w.scenario(), w.catalog(), w.partStates())) {
    if (s.id == id) return s.location;
  }
  return PartLocation::kElsewhere;
}

TEST(World, PartsStartAsleepInTheTrayAndStayPutWhileIdle) {
  auto w = makeWorld("case_a");
  auto before = w->partStates();
  w->step(1.0);
  auto after = w->partStates();
  ASSERT_EQ(before.size(), 23u);
  for (std::size_t i = 0; i < after.size(); ++i) {
    EXPECT_TRUE(after[i].asleep) << after[i].id;
    EXPECT_EQ((after[i].X_WO.matrix() - before[i].X_WO.matrix()).norm(), 0.0) << after[i].id;
    EXPECT_EQ(locationOf(*w, after[i].id), PartLocation::kInTray) << after[i].id;
  }
  EXPECT_NEAR(w->time(), 1.0, 1e-12);
}

class DropIntoBin : public ::testing::TestWithParam<std::string> {};

TEST_P(DropIntoBin, PartReleasedTwentyCentimetresAboveItsBinEndsInsideAtRest) {
  auto w = makeWorld("mini");
  const std::string id = GetParam();
  const PartState p0 = *w->partState(id);
  const BinSpec* bin = w->scenario().binFor(p0.part_class);
  ASSERT_NE(bin, nullptr);
  // 0.2 m above the rim, slightly off-centre and turned a little, as a real release would be.
  w->setPartPose(id, poseAt(bin->pose.x + 0.03, bin->pose.y - 0.02, bin->size_m.z() + 0.2,
                            bin->pose.yaw + 0.05));
  w->step(2.5);
  PartState p = *w->partState(id);
  EXPECT_EQ(locationOf(*w, id), PartLocation::kInOwnBin) << p.X_WO.translation().transpose();
  // Lies on the bin floor, flat.
  EXPECT_NEAR(p.X_WO.translation().z(), bin->floor_thickness_m, 0.004);
  EXPECT_GT(p.X_WO.linear()(2, 2), 0.99);
  EXPECT_TRUE(p.asleep);
}

INSTANTIATE_TEST_SUITE_P(EveryClass, DropIntoBin,
                         ::testing::Values("cover_plate_a_1", "cover_plate_b_1", "battery_module_1",
                                           "l_bracket_1"));

TEST(World, PartReleasedOverTheFloorEndsOnTheFloor) {
  auto w = makeWorld("mini");
  w->setPartPose("battery_module_1", poseAt(2.8, 0.3, 0.8, 0.4));
  w->step(2.0);
  PartState p = *w->partState("battery_module_1");
  EXPECT_EQ(locationOf(*w, "battery_module_1"), PartLocation::kOnFloor);
  EXPECT_NEAR(p.X_WO.translation().z(), 0.0, 0.003);
  EXPECT_NEAR(p.X_WO.translation().x(), 2.8, 0.05);  // it landed flat and did not skid away
}

TEST(World, StackedPartsInABinRestOnEachOther) {
  auto w = makeWorld("case_a");
  const BinSpec* bin = w->scenario().binFor(PartClass::kCoverPlateA);
  for (int k = 1; k <= 3; ++k) {
    w->setPartPose("cover_plate_a_" + std::to_string(k),
                   poseAt(bin->pose.x, bin->pose.y, bin->size_m.z() + 0.15, bin->pose.yaw));
    w->step(1.2);
  }
  std::vector<double> z;
  for (int k = 1; k <= 3; ++k) {
    const std::string id = "cover_plate_a_" + std::to_string(k);
    EXPECT_EQ(locationOf(*w, id), PartLocation::kInOwnBin) << id;
    z.push_back(w->partState(id)->X_WO.translation().z());
  }
  EXPECT_NEAR(z[0], 0.020, 0.003);
  EXPECT_NEAR(z[1] - z[0], 0.003, 0.002);  // plates 3 mm thick lie on top of each other
  EXPECT_NEAR(z[2] - z[1], 0.003, 0.002);
}

// Seven L brackets released one after another over their bin, as case A's mission does, at
// the spots and heights the place planner released them: they pile up, and every one stays in
// the bin (the contact once took the far end of a crossing bracket for the face to push out of,
// and threw one 1.5 m).
TEST(World, SevenBracketsDroppedOnEachOtherAllStayInTheirBin) {
  auto w = makeWorld("case_a");
  const double xy[7][2] = {{1.595, 2.237}, {1.741, 2.149}, {1.410, 2.358}, {1.582, 2.240},
                           {1.696, 2.173}, {1.471, 2.277}, {1.597, 2.228}};
  for (int k = 0; k < 7; ++k) {
    w->setPartPose("l_bracket_" + std::to_string(k + 1), poseAt(xy[k][0], xy[k][1], 0.6, 0.3 * k));
    w->step(3.0);
  }
  w->step(10.0);
  for (int k = 1; k <= 7; ++k) {
    const std::string id = "l_bracket_" + std::to_string(k);
    EXPECT_EQ(locationOf(*w, id), PartLocation::kInOwnBin) << id;
  }
}

// Brackets released on one spot, turned alternately by half a turn, tunnel into each other
// (4 mm legs): they must come apart gently. The squeeze once threw one 5.8 m high.
TEST(World, InterlockingBracketsAreNotThrownOutOfTheBin) {
  auto w = makeWorld("case_a");
  double highest = 0.0;
  for (int k = 0; k < 7; ++k) {
    w->setPartPose("l_bracket_" + std::to_string(k + 1), poseAt(1.4, 2.15, 0.2, (k % 2) * M_PI));
    for (int i = 0; i < 300; ++i) {
      w->step(0.01);
      for (int j = 0; j < k; ++j) {
        const double z = w->partState("l_bracket_" + std::to_string(j + 1))->X_WO.translation().z();
        highest = std::max(highest, z);
      }
    }
  }
  EXPECT_LT(highest, 0.3) << "a bracket already in the bin was thrown up";
  for (int k = 1; k <= 7; ++k) {
    const std::string id = "l_bracket_" + std::to_string(k);
    EXPECT_EQ(locationOf(*w, id), PartLocation::kInOwnBin) << id;
  }
}

// Eight battery modules stacked in their bin, each let go 5 cm above the one before, as the
// mission stacks them: the springs of a tall stack trade momentum back and forth every
// millisecond, and the stack must still fall asleep soon after the last module lands (once it
// stayed awake for a minute of simulated time, integrated all along).
TEST(World, AStackOfEightModulesFallsAsleepSoonAfterTheLastLands) {
  auto w = makeWorld("case_a");
  const BinSpec* bin = w->scenario().binFor(PartClass::kBatteryModule);
  const double floor_top = bin->floor_thickness_m;
  for (int k = 1; k <= 8; ++k) {
    const double z = floor_top + 0.035 * (k - 1) + 0.05;
    w->setPartPose("battery_module_" + std::to_string(k),
                   poseAt(bin->pose.x, bin->pose.y, z, bin->pose.yaw));
    w->step(1.5);
  }
  w->step(1.5);
  for (int k = 1; k <= 8; ++k) {
    const std::string id = "battery_module_" + std::to_string(k);
    EXPECT_EQ(locationOf(*w, id), PartLocation::kInOwnBin) << id;
    EXPECT_TRUE(w->partState(id)->asleep) << id;
  }
}

TEST(World, OptionsOutOfRangeAreRefusedByName) {
  const auto& a = testing::assets("case_a");
  for (const auto& [field, options] :
       {std::pair{"max_substep_s", WorldOptions{.max_substep_s = 0.0}},
        std::pair{"sleep_average_s", WorldOptions{.sleep_average_s = 0.0}}}) {
    try {
      World w(a.scenario, a.robot, a.catalog, 1, options);
      ADD_FAILURE() << field << " = 0 was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
}

// An L bracket let go 33 cm above one that lies in the bin turned the same way, 2 cm along its
// flange (case A seed 10's last bracket, released at the pose the place planner chose): the
// brackets nest, and the falling one must come to rest in the bin, not leap out of it.
TEST(World, ABracketDroppedOntoOneTurnedTheSameWayStaysInTheBin) {
  auto w = makeWorld("case_a");
  const auto pose = [](double x, double y, double z, double qw, double qx, double qy, double qz) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
    X.translation() = Eigen::Vector3d(x, y, z);
    return X;
  };
  w->setPartPose("l_bracket_7", pose(1.399872, 2.268532, 0.019691, -0.002549, 0, 0.000998, 1));
  w->step(2.0);
  ASSERT_TRUE(w->partState("l_bracket_7")->asleep);
  w->setPartPose("l_bracket_1", pose(1.398683, 2.248220, 0.349692, 0.000483, 0, 0.000998, 1));
  double highest = 0.0;
  for (int i = 0; i < 300; ++i) {
    w->step(0.01);
    highest = std::max(highest, w->partState("l_bracket_1")->X_WO.translation().z());
  }
  EXPECT_LT(highest, 0.36) << "the dropped bracket bounced up";
  for (const char* id : {"l_bracket_1", "l_bracket_7"})
    EXPECT_EQ(locationOf(*w, id), PartLocation::kInOwnBin) << id;
}

// Puts a part in the air so that its grasp face touches the cup, tilted about x by tilt_rad.
Eigen::Isometry3d partUnderCup(const World& w, const std::string& id, double tilt_rad) {
  Eigen::Isometry3d X_WE = w.framePose("suction_cup");
  const PartClassSpec& cls = w.catalog().at(w.partState(id)->part_class);
  // Grasp: cup axis (+z of E) = -z of O, cup centre on the grasp face centre.
  Eigen::Isometry3d X_EO = Eigen::Isometry3d::Identity();
  X_EO.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  X_EO = X_EO * Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitX());
  X_EO.translation() = Eigen::Vector3d::Zero();
  Eigen::Isometry3d X_WO = X_WE * X_EO;
  X_WO.translation() -= X_WO.linear() * cls.grasp_face_center_m;
  return X_WO;
}

TEST(World, VacuumAttachesWhenTheCupIsSquareOnTheFace) {
  auto w = makeWorld("mini");
  w->setPartPose("battery_module_1", partUnderCup(*w, "battery_module_1", 0.0));
  w->setVacuum(true);
  w->step(0.01);
  ASSERT_TRUE(w->isHolding());
  EXPECT_EQ(w->heldPartId().value_or(""), "battery_module_1");
}

TEST(World, GraspWithThirtyDegreeTiltDoesNotAttach) {
  auto w = makeWorld("mini");
  w->setPartPose("battery_module_1", partUnderCup(*w, "battery_module_1", 30.0 * M_PI / 180.0));
  w->setVacuum(true);
  w->step(0.01);
  EXPECT_FALSE(w->isHolding());
  Eigen::Isometry3d X_EO0 =
      w->framePose("suction_cup").inverse() * w->partState("battery_module_1")->X_WO;
  w->step(0.3);  // nothing holds the part to the cup: it leaves it
  EXPECT_FALSE(w->isHolding());
  Eigen::Isometry3d X_EO1 =
      w->framePose("suction_cup").inverse() * w->partState("battery_module_1")->X_WO;
  EXPECT_GT((X_EO1.translation() - X_EO0.translation()).norm(), 0.03);
}

TEST(World, GraspWithinTheTiltToleranceAttaches) {
  auto w = makeWorld("mini");
  w->setPartPose("cover_plate_b_1", partUnderCup(*w, "cover_plate_b_1", 8.0 * M_PI / 180.0));
  w->setVacuum(true);
  w->step(0.01);
  EXPECT_TRUE(w->isHolding());
}

TEST(World, HeldPartFollowsTheCupWithinAMillimetreAndFallsWhenReleased) {
  auto w = makeWorld("mini");
  w->setPartPose("battery_module_1", partUnderCup(*w, "battery_module_1", 0.0));
  w->setVacuum(true);
  w->step(0.01);
  ASSERT_TRUE(w->isHolding());
  Eigen::Isometry3d X_EO =
      w->framePose("suction_cup").inverse() * w->partState("battery_module_1")->X_WO;
  // Move the arm and the base, with another part falling so the integrator runs too.
  w->setPartPose("l_bracket_1", poseAt(2.5, 2.5, 1.0));
  std::vector<double> q = w->armJointPositions();
  JointTrajectory tr;
  tr.times_s = {1.0, 2.0};
  std::vector<double> q1 = q, q2 = q;
  q1[0] += 0.6;
  q1[3] -= 0.3;
  q2[1] += 0.3;
  tr.positions_rad = {toArmConfig(q1), toArmConfig(q2)};
  w->setArmTrajectory(tr);
  w->setBaseVelocity({0.3, 0.1, 0.2});
  double worst = 0.0;
  for (int i = 0; i < 200; ++i) {
    w->step(0.01);
    Eigen::Isometry3d err =
        (w->framePose("suction_cup") * X_EO).inverse() * w->partState("battery_module_1")->X_WO;
    worst = std::max(worst, err.translation().norm());
  }
  EXPECT_TRUE(w->armTrajectoryDone());
  EXPECT_LT(worst, 1e-3);
  for (std::size_t j = 0; j < q2.size(); ++j) EXPECT_NEAR(w->armJointPositions()[j], q2[j], 1e-9);
  w->setBaseVelocity({0, 0, 0});
  double z_release = w->partState("battery_module_1")->X_WO.translation().z();
  w->setVacuum(false);
  EXPECT_FALSE(w->isHolding());
  w->step(0.2);
  EXPECT_LT(w->partState("battery_module_1")->X_WO.translation().z(), z_release - 0.1);
}

TEST(World, PartHeavierThanThePayloadIsNotHeld) {
  const auto& a = testing::assets("mini");
  // A module weighing 12 kg: the same catalogue with the module's mass raised.
  nlohmann::json doc;
  {
    std::ifstream in(a.scenario.catalog_file);
    in >> doc;
  }
  doc["classes"]["battery_module"]["mass_kg"] = 12.0;
  std::string path = ::testing::TempDir() + "heavy_catalog.json";
  std::ofstream(path) << doc.dump();
  PartCatalog heavy = PartCatalog::load(path);
  World w(a.scenario, a.robot, heavy, 1);
  w.setPartPose("battery_module_1", partUnderCup(w, "battery_module_1", 0.0));
  w.setVacuum(true);
  w.step(0.01);
  EXPECT_FALSE(w.isHolding());
}

TEST(World, BaseNeverExceedsItsSpeedAndAccelerationLimits) {
  auto w = makeWorld("mini", 3);
  const BaseLimits& lim = w->robot().baseLimits();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  BaseTwist prev = w->baseVelocity();
  double max_v = 0, max_w = 0, max_a = 0, max_alpha = 0;
  const double dt = 0.01;
  for (int i = 0; i < 1000; ++i) {
    if (i % 50 == 0) w->setBaseVelocity({u(rng), u(rng), u(rng)});
    Pose2 p0 = w->trueBasePose();
    w->step(dt);
    Pose2 p1 = w->trueBasePose();
    BaseTwist v = w->baseVelocity();
    max_v = std::max(max_v, std::hypot(v.vx, v.vy));
    max_w = std::max(max_w, std::abs(v.wz));
    // World-frame velocity change over the tick (body-frame vectors rotated to W).
    double c0 = std::cos(p0.yaw), s0 = std::sin(p0.yaw), c1 = std::cos(p1.yaw),
           s1 = std::sin(p1.yaw);
    Eigen::Vector2d v0(c0 * prev.vx - s0 * prev.vy, s0 * prev.vx + c0 * prev.vy);
    Eigen::Vector2d v1(c1 * v.vx - s1 * v.vy, s1 * v.vx + c1 * v.vy);
    max_a = std::max(max_a, (v1 - v0).norm() / dt);
    max_alpha = std::max(max_alpha, std::abs(v.wz - prev.wz) / dt);
    // The pose moved consistently with the velocities (no teleporting).
    EXPECT_LE(std::hypot(p1.x - p0.x, p1.y - p0.y), lim.max_linear_speed_mps * dt + 1e-9);
    prev = v;
  }
  EXPECT_LE(max_v, lim.max_linear_speed_mps + 1e-9);
  EXPECT_LE(max_w, lim.max_angular_speed_radps + 1e-9);
  EXPECT_LE(max_a, lim.max_linear_accel_mps2 + 1e-6);
  EXPECT_LE(max_alpha, lim.max_angular_accel_radps2 + 1e-6);
  // The limits were actually reached (the commands asked for more).
  EXPECT_GT(max_v, 0.95 * lim.max_linear_speed_mps);
  EXPECT_GT(max_w, 0.95 * lim.max_angular_speed_radps);
  EXPECT_GT(max_a, 0.9 * lim.max_linear_accel_mps2);
}

TEST(World, OdometryDriftsFromTheTruthButStaysClose) {
  auto w = makeWorld("mini", 5);
  w->setBaseVelocity({0.5, 0.0, 0.1});
  w->step(10.0);
  Pose2 t = w->trueBasePose(), o = w->odometry();
  double err = std::hypot(t.x - o.x, t.y - o.y);
  EXPECT_GT(err, 1e-5);
  EXPECT_LT(err, 0.3);  // ~5 m driven, 1 % per metre
}

WorldSnapshot runScript(std::uint64_t seed) {
  auto w = makeWorld("mini", seed);
  w->setPartPose("cover_plate_b_1", poseAt(1.6, 1.9, 0.7, 0.1));
  w->setBaseVelocity({0.4, -0.2, 0.3});
  JointTrajectory tr;
  std::vector<double> q = w->armJointPositions();
  q[0] += 0.5;
  tr.times_s = {1.0};
  tr.positions_rad = {toArmConfig(q)};
  w->setArmTrajectory(tr);
  for (int i = 0; i < 150; ++i) w->step(0.01);
  return w->snapshot();
}

TEST(World, SameSeedGivesTheSameTrajectoryBitForBit) {
  WorldSnapshot a = runScript(42), b = runScript(42), c = runScript(43);
  EXPECT_EQ(a.base_odometry.x, b.base_odometry.x);
  EXPECT_EQ(a.base_odometry.y, b.base_odometry.y);
  EXPECT_EQ(a.base_odometry.yaw, b.base_odometry.yaw);
  EXPECT_EQ(a.base_pose_true.x, b.base_pose_true.x);
  ASSERT_EQ(a.parts.size(), b.parts.size());
  for (std::size_t i = 0; i < a.parts.size(); ++i) {
    EXPECT_EQ(a.parts[i].X_WO.matrix(), b.parts[i].X_WO.matrix()) << a.parts[i].id;
  }
  EXPECT_NE(a.base_odometry.x, c.base_odometry.x);    // the seed drives the odometry noise
  EXPECT_EQ(a.base_pose_true.x, c.base_pose_true.x);  // but not the truth
}

TEST(World, ObstaclesSpawnMoveAndExpire) {
  auto w = makeWorld("mini");
  std::uint64_t structure = w->sceneGeometry().structure_version;
  ObstacleSpec spec;
  spec.shape.kind = ObstacleShapeSpec::Kind::kCylinder;
  spec.shape.size_m = Eigen::Vector3d(0.5, 0.5, 1.8);
  spec.pose = Pose2{2.0, 2.5, 0.0};
  spec.lifetime_s = 0.5;
  int id = w->spawnObstacle(spec);
  const SceneGeometry& g = w->sceneGeometry();
  EXPECT_GT(g.structure_version, structure);
  auto it = std::find_if(g.bodies.begin(), g.bodies.end(),
                         [](const SceneBody& b) { return b.kind == BodyKind::kObstacle; });
  ASSERT_NE(it, g.bodies.end());
  EXPECT_EQ(it->name, "obstacle_" + std::to_string(id));
  std::uint64_t version = it->pose_version;
  w->moveObstacle(id, Pose2{2.2, 2.5, 0.0});
  const SceneGeometry& g2 = w->sceneGeometry();
  auto it2 = std::find_if(g2.bodies.begin(), g2.bodies.end(),
                          [](const SceneBody& b) { return b.kind == BodyKind::kObstacle; });
  EXPECT_GT(it2->pose_version, version);
  EXPECT_NEAR(it2->X_WB.translation().x(), 2.2, 1e-12);
  EXPECT_EQ(w->obstacles().size(), 1u);
  w->step(0.6);
  EXPECT_TRUE(w->obstacles().empty());
  EXPECT_THROW(w->moveObstacle(id, Pose2{}), std::out_of_range);
}

TEST(World, SceneGeometryBumpsVersionsOnlyForBodiesThatMoved) {
  auto w = makeWorld("mini");
  std::map<std::string, std::uint64_t> v0;
  for (const SceneBody& b : w->sceneGeometry().bodies) v0[b.name] = b.pose_version;
  w->setBaseVelocity({0.2, 0.0, 0.0});
  w->step(0.1);
  std::map<std::string, std::uint64_t> v1;
  for (const SceneBody& b : w->sceneGeometry().bodies) v1[b.name] = b.pose_version;
  EXPECT_EQ(v1["table"], v0["table"]);
  EXPECT_EQ(v1["battery_module_1"], v0["battery_module_1"]);
  EXPECT_GT(v1["base_link"], v0["base_link"]);
  EXPECT_GT(v1["iiwa_link_7"], v0["iiwa_link_7"]);
  // Robot links are placed where the URDF puts them.
  Eigen::Isometry3d X_WB = w->framePose("base_link");
  Pose2 p = w->trueBasePose();
  EXPECT_NEAR(X_WB.translation().x(), p.x, 1e-12);
  Eigen::Isometry3d X_BE = w->robot().framePoseInBase("suction_cup", w->armJointPositions());
  EXPECT_LT(((X_WB * X_BE).translation() - w->framePose("suction_cup").translation()).norm(), 1e-9);
}

TEST(World, ArmTrajectoryIsFollowedAndClampedToTheJointLimits) {
  auto w = makeWorld("mini");
  std::vector<double> q = w->armJointPositions();
  std::vector<double> target = q;
  target[1] = 3.0;  // beyond the 120 deg limit of joint 2
  JointTrajectory tr;
  tr.times_s = {0.5, 3.0};
  tr.positions_rad = {toArmConfig(q), toArmConfig(target)};
  w->setArmTrajectory(tr);
  double max_q2 = 0;
  for (int i = 0; i < 350; ++i) {
    w->step(0.01);
    max_q2 = std::max(max_q2, w->armJointPositions()[1]);
  }
  EXPECT_LE(max_q2, w->robot().armUpper()[1] + 1e-12);
  EXPECT_NEAR(w->armJointPositions()[1], w->robot().armUpper()[1], 1e-9);
  JointTrajectory bad;
  bad.times_s = {1.0, 0.5};
  bad.positions_rad = {toArmConfig(q), toArmConfig(q)};
  EXPECT_THROW(w->setArmTrajectory(bad), std::invalid_argument);
}

}  // namespace
}  // namespace evb::sim
