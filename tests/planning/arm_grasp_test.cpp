// GraspPlanner and PlacePlanner on the arm test scene: complete grasps of the flat classes,
// straight approach through the face normal (also of a tilted part), collision-free executed
// segments, IsReachable by side, failure reasons, a level release above the class's bin, and
// releases low in the bin reached by a straight descent, checked before any search.
#include <gtest/gtest.h>

#include "planning/grasp_planner.h"
#include "planning/place_planner.h"
#include "tests/planning/arm_fixture.h"

namespace evb::planning {
namespace {

using testing::testGeometry;
using testing::testKinematics;

class ArmGrasp : public ::testing::Test {
 protected:
  ArmGrasp() : scene_(testing::makeArmTestScene(testGeometry())), model_(testKinematics()) {
    model_.setScene(scene_.scene);
    look_ = testing::lookAtTable(scene_);
  }
  const testing::TestPart& part(const std::string& id) const {
    for (const auto& p : scene_.parts)
      if (p.id == id) return p;
    throw std::runtime_error("no part " + id);
  }
  GraspRequest request(const testing::TestPart& p) const {
    GraspRequest r;
    r.X_WO = p.X_WO;
    r.part = testGeometry().at(p.part_class);
    r.part_body_id = p.body_id;
    r.q_start = look_;
    return r;
  }
  // The executed trajectory (sampled as the sim follows it) touches nothing outside the
  // contact zone; checked every 2 ms.
  void expectTrajectoryFree(const JointTrajectory& t, const CheckOptions& check) {
    for (double time = 0.0; time <= t.duration_s(); time += 0.002)
      ASSERT_TRUE(model_.isValid(t.positionAt(time), check)) << "t = " << time;
  }
  // The place problem after grasping p as planned: the class's bin, from the grasp's safe pose,
  // the base beside the bin.
  PlaceRequest placeRequest(const testing::TestPart& p, const GraspPlan& g) {
    const testing::TestBin* bin = nullptr;
    for (const auto& b : scene_.bins)
      if (b.part_class == p.part_class) bin = &b;
    if (bin == nullptr) throw std::runtime_error("no bin for " + p.id);
    model_.setBasePose(bin->place_base_pose);
    PlaceRequest r;
    r.X_W_bin = testing::partPose(bin->pose.x, bin->pose.y, 0.0, bin->pose.yaw);
    r.bin_size_m = bin->size_m;
    r.part = testGeometry().at(p.part_class);
    r.X_EO = g.X_EO;
    r.part_body_id = p.body_id;
    r.q_start = g.q_safe;
    return r;
  }
  testing::ArmTestScene scene_;
  CollisionModel model_;
  ArmConfig look_;
};

TEST_F(ArmGrasp, PlansCompleteGraspsOfModulesAndPlates) {
  const auto& kin = model_.kinematics();
  for (const std::string id : {"battery_module_1", "battery_module_3", "cover_plate_a_1",
                               "cover_plate_b_1", "cover_plate_b_2"}) {
    SCOPED_TRACE(id);
    const auto& p = part(id);
    model_.setBasePose(scene_.nearestBasePose(p.X_WO.translation()));
    GraspPlanner planner(model_);
    const GraspPlan plan = planner.plan(request(p));
    ASSERT_TRUE(plan.ok()) << plan.message;
    ASSERT_EQ(plan.segments.size(), 4u);
    EXPECT_EQ(plan.segments[0].name, "to_pregrasp");
    EXPECT_EQ(plan.segments[3].name, "to_safe");
    EXPECT_FALSE(model_.holdsPart()) << "the planner restores the model";
    // Cup on the face centre (candidate 0 first), axis into the face.
    const Eigen::Isometry3d X_WE = model_.X_WB() * kin.toolPose(plan.q_grasp);
    const auto& g = testGeometry().at(p.part_class);
    if (plan.candidate == 0) {
      EXPECT_LT((X_WE.translation() - p.X_WO * g.grasp_face_center_O).norm(), 1e-3);
    }
    EXPECT_LT(angleBetween(X_WE.linear().col(2), -p.X_WO.linear().col(2)), 2e-3);
    // Approach: 10 cm straight down the cup axis.
    const Eigen::Vector3d p_pre = (model_.X_WB() * kin.toolPose(plan.q_pregrasp)).translation();
    EXPECT_NEAR((p_pre - X_WE.translation()).norm(), 0.10, 1e-3);
    EXPECT_LT(angleBetween(X_WE.translation() - p_pre, X_WE.linear().col(2)), 1e-2);
    // Safe pose 0.30 m above the grasp point; the part never tilts on the way.
    const Eigen::Vector3d p_safe = (model_.X_WB() * kin.toolPose(plan.q_safe)).translation();
    EXPECT_NEAR(p_safe.z() - X_WE.translation().z(), 0.30, 1e-3);
    EXPECT_LE(plan.max_tilt_rad, 5.0 * M_PI / 180.0);
    // Free segment executed as timed: clear of everything with the margin.
    expectTrajectoryFree(plan.segments[0].trajectory, CheckOptions{});
    // With the part held, the lift to the safe pose is clear of everything too.
    model_.attachPart(g.shapes_O, plan.X_EO, p.body_id);
    expectTrajectoryFree(plan.segments[3].trajectory, CheckOptions{});
    model_.detachPart();
  }
}

TEST_F(ArmGrasp, SameSeedGivesTheSameGrasp) {
  const auto& p = part("battery_module_3");
  model_.setBasePose(scene_.nearestBasePose(p.X_WO.translation()));
  GraspPlanner planner(model_);
  const GraspPlan a = planner.plan(request(p));
  const GraspPlan b = planner.plan(request(p));
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a.q_grasp, b.q_grasp);
  EXPECT_EQ(a.q_safe, b.q_safe);
  ASSERT_EQ(a.segments.size(), b.segments.size());
  for (std::size_t s = 0; s < a.segments.size(); ++s) {
    ASSERT_EQ(a.segments[s].path.size(), b.segments[s].path.size());
    for (std::size_t i = 0; i < a.segments[s].path.size(); ++i)
      EXPECT_EQ(a.segments[s].path[i], b.segments[s].path[i]);
    EXPECT_EQ(a.segments[s].trajectory.times_s, b.segments[s].trajectory.times_s);
  }
}

TEST_F(ArmGrasp, TiltedPartIsGraspedThroughItsFaceNormal) {
  // A module leaning 15 deg about its x axis, resting on a block so it clears the floor.
  const auto& g = testGeometry().at(sim::PartClass::kBatteryModule);
  sim::SceneGeometry scene = testing::makeArmTestScene(testGeometry(), false).scene;
  Eigen::Isometry3d X_WO = testing::partPose(0.1, -0.35, 0.60, 0.2);
  X_WO.rotate(Eigen::AngleAxisd(15.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()));
  sim::SceneBody body;
  body.id = 500;
  body.name = "battery_module_9";
  body.kind = sim::BodyKind::kPart;
  body.shapes = g.shapes_O;
  body.X_WB = X_WO;
  scene.bodies.push_back(body);
  model_.setScene(scene);
  model_.setBasePose(scene_.grasp_base_poses[1]);
  GraspPlanner planner(model_);
  GraspRequest r;
  r.X_WO = X_WO;
  r.part = g;
  r.part_body_id = 500;
  r.q_start = look_;
  const GraspPlan plan = planner.plan(r);
  ASSERT_TRUE(plan.ok()) << plan.message;
  const Eigen::Isometry3d X_WE = model_.X_WB() * model_.kinematics().toolPose(plan.q_grasp);
  EXPECT_LT(angleBetween(X_WE.linear().col(2), -X_WO.linear().col(2)), 2e-3);
  EXPECT_NEAR(angleBetween(X_WE.linear().col(2), -Eigen::Vector3d::UnitZ()), 15.0 * M_PI / 180,
              2e-3);
  // The part then keeps that tilt (the post-grasp orientation) up to the safe pose.
  EXPECT_LE(plan.max_tilt_rad, 5.0 * M_PI / 180.0);
  // Held through the face centre: the part's origin is the module's height below the cup.
  EXPECT_NEAR(plan.X_EO.translation().norm(), g.height_m, 1e-3);
}

TEST_F(ArmGrasp, ReachabilityDependsOnTheSide) {
  const auto& p = part("battery_module_2");  // y = -0.40: the bottom side's half
  GraspPlanner planner(model_);
  const auto& g = testGeometry().at(p.part_class);
  const Reachability near =
      planner.isReachable(p.X_WO, g, p.body_id, scene_.grasp_base_poses[1], look_);
  EXPECT_TRUE(near.reachable);
  EXPECT_EQ(near.reason, ArmFailure::kNone);
  const Reachability far =
      planner.isReachable(p.X_WO, g, p.body_id, scene_.grasp_base_poses[4], look_);
  EXPECT_FALSE(far.reachable);
  EXPECT_EQ(far.reason, ArmFailure::kNoIk);
  // isReachable leaves the model's base pose as it was.
  model_.setBasePose(scene_.grasp_base_poses[0]);
  planner.isReachable(p.X_WO, g, p.body_id, scene_.grasp_base_poses[1], look_);
  EXPECT_EQ(model_.basePose().x, scene_.grasp_base_poses[0].x);
}

TEST_F(ArmGrasp, FailuresSayWhy) {
  const auto& p = part("battery_module_2");
  model_.setBasePose(scene_.grasp_base_poses[4]);  // the far side
  GraspPlanner planner(model_);
  GraspPlan plan = planner.plan(request(p));
  EXPECT_EQ(plan.failure, ArmFailure::kNoIk);
  EXPECT_NE(plan.message.find("out of reach"), std::string::npos) << plan.message;
  model_.setBasePose(scene_.grasp_base_poses[1]);
  GraspRequest r = request(p);
  const IkResult in_table = model_.kinematics().solveIk(
      model_.X_WB().inverse() * testing::cupDownAt({0.22, -0.45, 0.52}), look_);
  ASSERT_TRUE(in_table.ok);
  r.q_start = in_table.q;
  plan = planner.plan(r);
  EXPECT_EQ(plan.failure, ArmFailure::kStartInCollision);
  EXPECT_NE(plan.message.find("table"), std::string::npos) << plan.message;
}

TEST_F(ArmGrasp, PlacesTheHeldPartLevelAboveItsBin) {
  const auto& p = part("cover_plate_a_1");
  model_.setBasePose(scene_.nearestBasePose(p.X_WO.translation()));
  GraspPlanner grasp(model_);
  const GraspPlan g = grasp.plan(request(p));
  ASSERT_TRUE(g.ok()) << g.message;
  const testing::TestBin* bin = nullptr;
  for (const auto& b : scene_.bins)
    if (b.part_class == p.part_class) bin = &b;
  ASSERT_NE(bin, nullptr);
  model_.setBasePose(bin->place_base_pose);
  PlacePlanner place(model_);
  PlaceRequest r;
  r.X_W_bin = testing::partPose(bin->pose.x, bin->pose.y, 0.0, bin->pose.yaw);
  r.bin_size_m = bin->size_m;
  r.part = testGeometry().at(p.part_class);
  r.X_EO = g.X_EO;
  r.part_body_id = p.body_id;
  r.q_start = g.q_safe;
  const PlacePlan plan = place.plan(r);
  ASSERT_TRUE(plan.ok()) << plan.message;
  ASSERT_EQ(plan.segments.size(), 1u);
  EXPECT_FALSE(model_.holdsPart());
  // The part, held as planned, ends level, centred over the bin, 8 cm above its rim, and
  // lined up with the bin (a 0.50 m plate into a 0.56 m wide bin).
  const Eigen::Isometry3d X_WO =
      model_.X_WB() * model_.kinematics().toolPose(plan.q_release) * g.X_EO;
  EXPECT_LT(angleBetween(X_WO.linear().col(2), Eigen::Vector3d::UnitZ()), 2e-3);
  EXPECT_NEAR(X_WO.translation().z(), 0.5 + 0.08, 1e-3);
  EXPECT_LT((X_WO.translation().head<2>() - Eigen::Vector2d(bin->pose.x, bin->pose.y)).norm(),
            1e-3);
  EXPECT_GT(std::abs(X_WO.linear().col(0).x()), std::cos(1e-2));
  EXPECT_LE(plan.max_tilt_rad, 5.0 * M_PI / 180.0);
  model_.attachPart(r.part.shapes_O, g.X_EO, p.body_id);
  expectTrajectoryFree(plan.segments[0].trajectory, CheckOptions{});
  model_.detachPart();
}

TEST_F(ArmGrasp, RulesOutBlockedReleasesBeforeSearchingForAPath) {
  // A 0.50 m plate in a bin 0.56 m wide inside: lowered into the bin it would hit the walls
  // (margin included), so only the release above the rim remains. The straight descent says so
  // in a few checks (the line blocked above -0.15 m rules out both lower heights at once); the
  // one search is for the release that works.
  const auto& p = part("cover_plate_a_1");
  model_.setBasePose(scene_.nearestBasePose(p.X_WO.translation()));
  const GraspPlan g = GraspPlanner(model_).plan(request(p));
  ASSERT_TRUE(g.ok()) << g.message;
  PlaceRequest r = placeRequest(p, g);
  const PlacePlan plan = PlacePlanner(model_).plan(r);
  ASSERT_TRUE(plan.ok()) << plan.message;
  const double rim_z = r.bin_size_m.z();
  EXPECT_NEAR(plan.X_WO_release.translation().z(), rim_z + 0.08, 1e-9);
  EXPECT_EQ(plan.descents_tried, 1);
  EXPECT_EQ(plan.searches, 1);
  // Planning straight to every release instead (no descents) ends at the same release.
  r.descent_start_m = -1e9;
  const PlacePlan direct = PlacePlanner(model_).plan(r);
  ASSERT_TRUE(direct.ok()) << direct.message;
  EXPECT_NEAR(direct.X_WO_release.translation().z(), rim_z + 0.08, 1e-9);
  EXPECT_EQ(direct.descents_tried, 0);
}

TEST_F(ArmGrasp, PlacesSmallPartsLowInTheirBinsLevelAndCollisionFree) {
  int inside = 0;
  for (const std::string id : {"cover_plate_b_1", "battery_module_1", "l_bracket_1"}) {
    SCOPED_TRACE(id);
    const auto& p = part(id);
    model_.setBasePose(scene_.nearestBasePose(p.X_WO.translation()));
    const GraspPlan g = GraspPlanner(model_).plan(request(p));
    if (!g.ok()) continue;  // not every part is graspable from the test's base poses
    const PlaceRequest r = placeRequest(p, g);
    const PlacePlan plan = PlacePlanner(model_).plan(r);
    ASSERT_TRUE(plan.ok()) << plan.message;
    ASSERT_GE(plan.segments.size(), 1u);
    // One free motion per call at most per spot; the part level (tilt within 1 deg all the
    // way), at one of the release heights, where the plan says.
    EXPECT_EQ(plan.searches, 1);
    EXPECT_LE(plan.max_tilt_rad, M_PI / 180.0);
    const Eigen::Isometry3d X_WO =
        model_.X_WB() * model_.kinematics().toolPose(plan.q_release) * g.X_EO;
    EXPECT_LT((X_WO.translation() - plan.X_WO_release.translation()).norm(), 1e-3);
    EXPECT_LT(angleBetween(X_WO.linear().col(2), Eigen::Vector3d::UnitZ()), M_PI / 180.0);
    const double clearance = X_WO.translation().z() - r.bin_size_m.z();
    bool on_a_height = false;
    for (double c : r.release_clearances_m) on_a_height |= std::abs(c - clearance) < 1e-3;
    EXPECT_TRUE(on_a_height) << clearance;
    if (clearance < 0.0) ++inside;
    // Below the descent's start, the way out is the descent backwards.
    ASSERT_EQ(plan.segments.size(), clearance < r.descent_start_m - 1e-6 ? 2u : 1u);
    if (plan.segments.size() == 2) {
      EXPECT_EQ(plan.segments[1].name, "retreat");
      EXPECT_EQ(plan.segments[1].path.front(), plan.q_release);
      const Eigen::Vector3d top =
          (model_.X_WB() * model_.kinematics().toolPose(plan.segments[1].path.back()) * g.X_EO)
              .translation();
      EXPECT_NEAR(top.z(), r.bin_size_m.z() + r.descent_start_m, 1e-3);
    }
    const JointTrajectory& t = plan.segments[0].trajectory;
    EXPECT_LT((t.positionAt(t.duration_s()) - plan.q_release).cwiseAbs().maxCoeff(), 1e-6);
    model_.attachPart(r.part.shapes_O, g.X_EO, p.body_id);
    expectTrajectoryFree(t, CheckOptions{});
    double worst_tilt = 0.0;
    for (double time = 0.0; time <= t.duration_s(); time += 0.01)
      worst_tilt = std::max(
          worst_tilt,
          angleBetween((model_.X_WB() * model_.kinematics().toolPose(t.positionAt(time)) * g.X_EO)
                           .linear()
                           .col(2),
                       Eigen::Vector3d::UnitZ()));
    EXPECT_LE(worst_tilt, M_PI / 180.0);
    model_.detachPart();
  }
  EXPECT_GE(inside, 1) << "no part was released inside its bin";
}

}  // namespace
}  // namespace evb::planning
