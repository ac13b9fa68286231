// ArmPlanner: paths are collision-free when re-checked 4x finer than planned, within the joint
// limits, repeatable by seed; the tilt constraint holds along the dense path; failures say why.
#include "planning/arm_planner.h"

#include <gtest/gtest.h>

#include "tests/planning/arm_fixture.h"

namespace evb::planning {
namespace {

using testing::testGeometry;
using testing::testKinematics;

class ArmPlanning : public ::testing::Test {
 protected:
  ArmPlanning() : scene_(testing::makeArmTestScene(testGeometry())), model_(testKinematics()) {
    // A 0.5 m high wall across the tray in front of the robot: the arm has to go over it.
    sim::SceneBody wall;
    wall.id = 1000;
    wall.name = "test_wall";
    wall.shapes = {testing::box({0.0, -0.30, 0.80}, {0.04, 0.50, 0.50})};
    scene_.scene.bodies.push_back(wall);
    model_.setScene(scene_.scene);
    model_.setBasePose(scene_.grasp_base_poses[1]);
    look_ = testing::lookAtTable(scene_);
    const IkResult left = testing::solveCupDown(model_, {-0.30, -0.25, 0.75}, look_);
    const IkResult right = testing::solveCupDown(model_, {0.30, -0.25, 0.75}, look_);
    EXPECT_TRUE(left.ok && right.ok);
    left_ = left.q;
    right_ = right.q;
  }

  // Every point 2.5 mm of robot motion apart along the path touches nothing (margin off).
  void expectCollisionFree(const ArmPlanner& planner, const std::vector<ArmConfig>& path,
                           const CheckOptions& check = {}) {
    CheckOptions contact = check;
    contact.use_margin = false;
    const double planned_step = model_.options().margin_m;
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
      EXPECT_TRUE(testKinematics().withinLimits(path[i], 1e-9));
      const int n = planner.segmentSteps(path[i], path[i + 1], planned_step / 4);
      for (int k = 0; k <= n; ++k) {
        const ArmConfig q = path[i] + (path[i + 1] - path[i]) * (double(k) / n);
        ASSERT_TRUE(model_.isValid(q, contact)) << "segment " << i << " step " << k;
      }
    }
  }

  testing::ArmTestScene scene_;
  CollisionModel model_;
  ArmConfig look_, left_, right_;
};

TEST_F(ArmPlanning, RrtConnectGoesOverTheWallCollisionFree) {
  ArmPlanner planner(model_);
  ASSERT_FALSE(planner.isSegmentValid(left_, right_, {}, 0.01)) << "the wall must block";
  ArmPlanRequest request;
  request.start = left_;
  request.goal = right_;
  const ArmPlanResult result = planner.plan(request);
  ASSERT_TRUE(result.ok()) << result.message;
  ASSERT_GE(result.path.size(), 3u);
  EXPECT_EQ(result.path.front(), left_);
  EXPECT_EQ(result.path.back(), right_);
  expectCollisionFree(planner, result.path);
  EXPECT_LT(result.total_time_s, 1.0);
}

TEST_F(ArmPlanning, RrtAlsoSolvesAroundAPostCollisionFree) {
  sim::SceneGeometry scene = scene_.scene;
  scene.bodies.back().shapes = {testing::box({0.0, -0.25, 0.70}, {0.12, 0.12, 0.30})};
  model_.setScene(scene);
  ArmPlanner planner(model_);
  ASSERT_FALSE(planner.isSegmentValid(left_, right_, {}, 0.01)) << "the post must block";
  // The single-tree RRT (the paper's planner) is much less reliable than RRTConnect: ask for
  // success in a few of five seeds, and a collision-free path each time.
  int solved = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    ArmPlanRequest request;
    request.start = left_;
    request.goal = right_;
    request.planner = PlannerType::kRrt;
    request.time_limit_s = 0.5;
    request.seed = seed;
    const ArmPlanResult result = planner.plan(request);
    if (!result.ok()) {
      EXPECT_EQ(result.failure, ArmFailure::kNoPlanInTime);
      continue;
    }
    ++solved;
    expectCollisionFree(planner, result.path);
  }
  EXPECT_GE(solved, 2);
}

TEST_F(ArmPlanning, SameSeedGivesTheSamePath) {
  ArmPlanner planner(model_);
  ArmPlanRequest request;
  request.start = left_;
  request.goal = right_;
  request.seed = 42;
  const ArmPlanResult a = planner.plan(request);
  const ArmPlanResult b = planner.plan(request);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a.path.size(), b.path.size());
  for (std::size_t i = 0; i < a.path.size(); ++i) EXPECT_EQ(a.path[i], b.path[i]);
}

TEST_F(ArmPlanning, DirectMotionNeedsNoTree) {
  ArmPlanner planner(model_);
  ArmPlanRequest request;
  request.start = look_;
  request.goal = left_;
  const ArmPlanResult result = planner.plan(request);
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result.path.size(), 2u);
  expectCollisionFree(planner, result.path);
}

TEST_F(ArmPlanning, FailuresComeWithReasons) {
  ArmPlanner planner(model_);
  const IkResult in_table = model_.kinematics().solveIk(
      model_.X_WB().inverse() * testing::cupDownAt({0.22, -0.45, 0.52}), look_);
  ASSERT_TRUE(in_table.ok);
  ArmPlanRequest request;
  request.start = in_table.q;
  request.goal = right_;
  ArmPlanResult r = planner.plan(request);
  EXPECT_EQ(r.failure, ArmFailure::kStartInCollision);
  EXPECT_NE(r.message.find("table"), std::string::npos) << r.message;
  request.start = left_;
  request.goal = in_table.q;
  EXPECT_EQ(planner.plan(request).failure, ArmFailure::kGoalInCollision);
  request.goal = right_;
  request.time_limit_s = 1e-5;
  r = planner.plan(request);
  EXPECT_EQ(r.failure, ArmFailure::kNoPlanInTime);
  EXPECT_TRUE(r.path.empty());
  request.time_limit_s = 1.0;
  request.goal[0] = std::nan("");
  EXPECT_EQ(planner.plan(request).failure, ArmFailure::kInvalidInput);
  request.goal = right_;
  request.goal[1] = 3.0;  // beyond joint 2's 120 deg
  EXPECT_EQ(planner.plan(request).failure, ArmFailure::kInvalidInput);
  EXPECT_EQ(toString(ArmFailure::kNoPlanInTime), "no_plan_in_time");
}

TEST_F(ArmPlanning, ConstrainedPathKeepsTheCupAxisVertical) {
  // A 0.3 m post on the tray instead of the wall: the vertical cup can pass around or above it.
  sim::SceneGeometry scene = scene_.scene;
  scene.bodies.back().shapes = {testing::box({0.0, -0.25, 0.70}, {0.12, 0.12, 0.30})};
  model_.setScene(scene);
  ArmPlanner planner(model_);
  ASSERT_FALSE(planner.isSegmentValid(left_, right_, {}, 0.01)) << "the post must block";
  ArmPlanRequest request;
  request.start = left_;
  request.goal = right_;
  OrientationConstraint constraint;  // cup axis down, 5 deg
  request.orientation = constraint;
  // A guard, not a budget: a sanitizer build checks several times slower.
  request.time_limit_s = 60.0;
  const ArmPlanResult result = planner.plan(request);
  ASSERT_TRUE(result.ok()) << result.message;
  expectCollisionFree(planner, result.path);
  const double tilt = planner.maxTilt(result.path, constraint.axis_B, 0.001);
  EXPECT_LE(tilt, constraint.tolerance_rad);
  EXPECT_LT(tilt, 0.01) << "the projection keeps the axis far inside the tolerance";
  EXPECT_NEAR(result.max_tilt_rad, planner.maxTilt(result.path, constraint.axis_B), 1e-12);
  // Without the constraint the same problem tilts the cup on the way over the wall.
  request.orientation.reset();
  const ArmPlanResult free = planner.plan(request);
  ASSERT_TRUE(free.ok());
  EXPECT_GT(planner.maxTilt(free.path, constraint.axis_B), tilt);
}

TEST_F(ArmPlanning, ConstraintThatTheStartViolatesIsReported) {
  ArmPlanner planner(model_);
  ArmPlanRequest request;
  request.start = left_;
  request.goal = right_;
  OrientationConstraint constraint;
  constraint.axis_B = Eigen::Vector3d(std::sin(0.5), 0.0, -std::cos(0.5));  // 29 deg off
  request.orientation = constraint;
  const ArmPlanResult r = planner.plan(request);
  EXPECT_EQ(r.failure, ArmFailure::kConstraintNotSatisfiable);
  EXPECT_NE(r.message.find("tilt"), std::string::npos);
}

TEST_F(ArmPlanning, AStartAtAJointLimitStaysWithinItWhenProjectedOntoTheConstraint) {
  // A carrying posture with joint 4 at its upper limit (from a case B run): the projection's
  // least-norm step alone moves joint 4 1.4e-5 rad past the limit, and every plan to the bin
  // failed there.
  ArmConfig start, goal;
  start << -1.3514974171131713, 1.6863471816380113, -2.053268730746445, 2.094394,
      1.2117842901281208, 1.222456852783006, 2.881889271398247;
  goal << -0.9518213758672546, 1.6682322810147279, -2.2468166651203934, 1.9330686501890872,
      1.1889506794912317, 0.9911754070783723, 1.5932739800887663;
  ASSERT_NEAR(start[3], testKinematics().limits().upper_rad[3], 2e-6);
  sim::SceneGeometry open_scene = scene_.scene;
  open_scene.bodies.clear();  // the posture is from another scene: only the robot itself counts
  model_.setScene(open_scene);
  ArmPlanner planner(model_);
  ASSERT_TRUE(model_.isValid(start, {}));
  ArmPlanRequest request;
  request.start = start;
  request.goal = goal;
  OrientationConstraint constraint;
  request.orientation = constraint;
  request.time_limit_s = 60.0;
  const ArmPlanResult r = planner.plan(request);
  ASSERT_TRUE(r.ok()) << r.message;
  expectCollisionFree(planner, r.path);
  EXPECT_LE(r.max_tilt_rad, constraint.tolerance_rad);
}

TEST_F(ArmPlanning, JointFiveWorkaroundReportsItsMeasuredTilt) {
  ArmPlanner planner(model_);
  ArmPlanRequest request;
  request.start = left_;
  request.goal = right_;
  OrientationConstraint constraint;
  constraint.mode = OrientationMode::kJoint5Limit;
  request.orientation = constraint;
  const ArmPlanResult r = planner.plan(request);
  // Either within tolerance or flagged; the reported tilt is the path's.
  ASSERT_FALSE(r.path.empty()) << r.message;
  EXPECT_NEAR(r.max_tilt_rad, planner.maxTilt(r.path, constraint.axis_B), 1e-12);
  EXPECT_EQ(r.ok(), r.max_tilt_rad <= constraint.tolerance_rad);
  expectCollisionFree(planner, r.path);
}

TEST_F(ArmPlanning, CartesianLineKeepsTheCupOnTheLine) {
  ArmPlanner planner(model_);
  const auto& kin = model_.kinematics();
  const Eigen::Isometry3d X0 = kin.toolPose(left_);
  CartesianRequest line;
  line.start = left_;
  line.X_BE_goal = X0;
  line.X_BE_goal.translation() += 0.10 * X0.linear().col(2);  // 10 cm along the cup axis
  const ArmPlanResult r = planner.planCartesian(line);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_GE(r.path.size(), 20u);
  const Eigen::Vector3d axis = X0.linear().col(2);
  for (const auto& q : r.path) {
    const Eigen::Isometry3d X = kin.toolPose(q);
    const Eigen::Vector3d d = X.translation() - X0.translation();
    EXPECT_LT((d - d.dot(axis) * axis).norm(), 1e-4);
    EXPECT_LT(Eigen::AngleAxisd(X.linear() * X0.linear().transpose()).angle(), 1e-3);
  }
  EXPECT_LT((kin.toolPose(r.path.back()).translation() - line.X_BE_goal.translation()).norm(),
            1e-4);
  expectCollisionFree(planner, r.path);
  // Down into the tray floor the line is blocked.
  line.X_BE_goal.translation() += 0.25 * axis;
  EXPECT_FALSE(planner.planCartesian(line).ok());
}

}  // namespace
}  // namespace evb::planning
