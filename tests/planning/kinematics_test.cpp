// Kinematics: FK against the iiwa's known geometry, Jacobian against finite differences, IK round
// trips with joint limits, free tool-axis rotation and rejection by an acceptance test.
#include "planning/kinematics.h"

#include <gtest/gtest.h>

#include <chrono>
#include <random>

#include "planning/planning_error.h"
#include "tests/support/sanitizer.h"

namespace evb::planning {
namespace {

const Kinematics& kin() {
  static const Kinematics k = Kinematics(
      sim::RobotModel::load(std::string(EVB_SOURCE_ROOT) + "/assets/robot/kmr_iiwa.json"));
  return k;
}

TEST(Kinematics, ReadsSevenArmJointsWithUrdfAndJsonLimits) {
  ASSERT_EQ(kin().jointNames().size(), 7u);
  EXPECT_EQ(kin().jointNames()[0], "iiwa_joint_1");
  EXPECT_EQ(kin().jointNames()[6], "iiwa_joint_7");
  EXPECT_NEAR(kin().limits().upper_rad[1], 2.094395, 1e-9);
  EXPECT_NEAR(kin().limits().max_velocity_radps[4], 2.268928, 1e-9);
  EXPECT_NEAR(kin().limits().max_accel_radps2[3], 11.36, 1e-12);
  EXPECT_GE(kin().linkIndex("iiwa_link_7"), 0);
  EXPECT_EQ(kin().linkIndex("no_such_link"), -1);
}

TEST(Kinematics, ZeroConfigurationIsTheStraightUpArm) {
  const Eigen::Vector3d p_B_shoulder_base(0.363, -0.184, 0.70);  // iiwa_link_0 origin
  const ArmConfig q = ArmConfig::Zero();
  const int flange = kin().linkIndex("iiwa_flange");
  const Eigen::Isometry3d X_BF = kin().linkPose(q, flange);
  // 0.36 (base to J2) + 0.42 (J2 to J4) + 0.40 (J4 to J6) + 0.126 (J6 to flange).
  const Eigen::Vector3d expected =
      p_B_shoulder_base + Eigen::Vector3d(0, 0, 0.36 + 0.42 + 0.40 + 0.126);
  EXPECT_LT((X_BF.translation() - expected).norm(), 1e-9) << X_BF.translation().transpose();
  // The cup is 0.09 m further along the flange z, which points straight up.
  const Eigen::Isometry3d X_BE = kin().toolPose(q);
  EXPECT_LT((X_BE.translation() - (expected + Eigen::Vector3d(0, 0, 0.09))).norm(), 1e-9);
  EXPECT_NEAR(X_BE.linear().col(2).z(), 1.0, 1e-12);
  // The camera looks along the tool axis, 0.075 m beside it.
  const Eigen::Isometry3d X_BC = kin().cameraPose(q);
  EXPECT_NEAR(X_BC.linear().col(2).dot(X_BE.linear().col(2)), 1.0, 1e-12);
  EXPECT_NEAR((X_BC.translation() - X_BF.translation()).norm(), std::hypot(0.075, 0.045), 1e-9);
}

TEST(Kinematics, ElbowAtNinetyDegreesMovesTheWristHorizontally) {
  // With joint 4 at +90 deg, the forearm (0.40 m to J6, 0.126 m to the flange) is horizontal.
  ArmConfig q = ArmConfig::Zero();
  q[3] = M_PI / 2;
  const Eigen::Vector3d p_BF = kin().linkPose(q, kin().linkIndex("iiwa_flange")).translation();
  EXPECT_NEAR(p_BF.z(), 0.70 + 0.36 + 0.42, 1e-9);
  EXPECT_NEAR(std::hypot(p_BF.x() - 0.363, p_BF.y() + 0.184), 0.40 + 0.126, 1e-9);
}

TEST(Kinematics, JacobianMatchesFiniteDifferences) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int trial = 0; trial < 5; ++trial) {
    ArmConfig q;
    for (int j = 0; j < kArmDof; ++j) q[j] = u(rng);
    const auto J = kin().jacobian(q, kin().toolLink());
    const Eigen::Isometry3d X0 = kin().toolPose(q);
    for (int j = 0; j < kArmDof; ++j) {
      ArmConfig dq = q;
      const double h = 1e-6;
      dq[j] += h;
      const Eigen::Isometry3d X1 = kin().toolPose(dq);
      const Eigen::Vector3d v = (X1.translation() - X0.translation()) / h;
      const Eigen::AngleAxisd aa(X1.linear() * X0.linear().transpose());
      const Eigen::Vector3d w = aa.angle() * aa.axis() / h;
      EXPECT_LT((v - J.block<3, 1>(3, j)).norm(), 1e-4);
      EXPECT_LT((w - J.block<3, 1>(0, j)).norm(), 1e-4);
    }
  }
}

TEST(Kinematics, IkRoundTripsRandomReachablePosesWithinLimits) {
  std::mt19937 rng(7);
  const ArmLimits& lim = kin().limits();
  int solved = 0;
  const int n = 100;
  for (int trial = 0; trial < n; ++trial) {
    ArmConfig q_true;
    for (int j = 0; j < kArmDof; ++j)
      q_true[j] = std::uniform_real_distribution<double>(0.9 * lim.lower_rad[j],
                                                         0.9 * lim.upper_rad[j])(rng);
    const Eigen::Isometry3d X_BE = kin().toolPose(q_true);
    // Reference near but not at the true configuration, as when re-planning from a close pose.
    ArmConfig q_ref = q_true;
    for (int j = 0; j < kArmDof; ++j) q_ref[j] += std::normal_distribution<double>(0, 0.3)(rng);
    IkOptions options;
    options.seed = trial + 1;
    const IkResult r = kin().solveIk(X_BE, kin().clampToLimits(q_ref), options);
    if (!r.ok) continue;
    ++solved;
    EXPECT_TRUE(kin().withinLimits(r.q));
    const Eigen::Isometry3d X = kin().toolPose(r.q);
    EXPECT_LT((X.translation() - X_BE.translation()).norm(), 1e-4);
    EXPECT_LT(Eigen::AngleAxisd(X.linear() * X_BE.linear().transpose()).angle(), 1e-3);
  }
  EXPECT_GE(solved, 97) << "IK should solve nearly every reachable pose";
}

TEST(Kinematics, IkReturnsTheSolutionClosestToTheReference) {
  ArmConfig q_true;
  q_true << 0.3, 0.6, -0.2, -1.2, 0.4, 0.9, 0.1;
  const Eigen::Isometry3d X_BE = kin().toolPose(q_true);
  const IkResult r = kin().solveIk(X_BE, q_true);
  ASSERT_TRUE(r.ok);
  EXPECT_LT((r.q - q_true).norm(), 1e-3);
}

TEST(Kinematics, IkWithFreeAxisRotationOnlyMatchesTheCupAxis) {
  ArmConfig q_true;
  q_true << -0.5, 0.7, 0.1, -1.4, -0.2, 0.8, 0.0;
  Eigen::Isometry3d X_BE = kin().toolPose(q_true);
  // Spin the target about its own z by 2 rad: with a free axis the same pose still solves and
  // the reference's own rotation about the axis is kept (the solution stays close).
  X_BE.rotate(Eigen::AngleAxisd(2.0, Eigen::Vector3d::UnitZ()));
  IkOptions options;
  options.free_axis_rotation = true;
  const IkResult r = kin().solveIk(X_BE, q_true, options);
  ASSERT_TRUE(r.ok);
  const Eigen::Isometry3d X = kin().toolPose(r.q);
  EXPECT_LT((X.translation() - X_BE.translation()).norm(), 1e-4);
  EXPECT_LT(angleBetween(X.linear().col(2), X_BE.linear().col(2)), 1e-3);
  EXPECT_LT((r.q - q_true).norm(), 1e-3);
}

TEST(Kinematics, IkFailsForAnUnreachablePoseAndHonoursTheAcceptanceTest) {
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(3.0, 0.0, 1.0);
  const IkResult r = kin().solveIk(far, ArmConfig::Zero());
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.seeds_tried, IkOptions{}.max_seeds);

  ArmConfig q_true;
  q_true << 0.3, 0.6, -0.2, -1.2, 0.4, 0.9, 0.1;
  const IkResult rejected = kin().solveIk(kin().toolPose(q_true), q_true, {},
                                          [](const ArmConfig& q) { return q[0] < 0.0; });
  // Only solutions with joint 1 negative are accepted.
  if (rejected.ok) {
    EXPECT_LT(rejected.q[0], 0.0);
  }
  EXPECT_GT(rejected.converged_rejected, 0);
}

TEST(Kinematics, MedianIkTimeIsWellBelowAMillisecond) {
  if (::evb::testing::kBuiltWithAddressSanitizer) {
    GTEST_SKIP() << "timing means nothing under AddressSanitizer";
  }
  std::mt19937 rng(11);
  const ArmLimits& lim = kin().limits();
  std::vector<double> ms;
  for (int trial = 0; trial < 50; ++trial) {
    ArmConfig q_true;
    for (int j = 0; j < kArmDof; ++j)
      q_true[j] = std::uniform_real_distribution<double>(0.8 * lim.lower_rad[j],
                                                         0.8 * lim.upper_rad[j])(rng);
    IkOptions options;
    options.max_solutions = 1;
    const auto t0 = std::chrono::steady_clock::now();
    kin().solveIk(kin().toolPose(q_true), ArmConfig::Zero(), options);
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
  EXPECT_LT(ms[ms.size() / 2], 1.0);
}

TEST(Kinematics, TakesTheArmChainAndItsLimitsFromTheRobotModel) {
  const sim::RobotModel robot =
      sim::RobotModel::load(std::string(EVB_SOURCE_ROOT) + "/assets/robot/kmr_iiwa.json");
  const Kinematics& k = kin();
  ASSERT_EQ(k.jointNames().size(), static_cast<std::size_t>(kArmDof));
  for (int j = 0; j < kArmDof; ++j) {
    EXPECT_EQ(k.jointNames()[j], robot.armJoints()[j]);
    EXPECT_EQ(k.limits().lower_rad[j], robot.armLower()[j]);
    EXPECT_EQ(k.limits().max_accel_radps2[j], robot.armMaxAccel()[j]);
  }
  // The same FK as the simulator's model of the robot, to rounding.
  const std::vector<double> q = {0.3, -0.5, 0.2, 1.1, -0.4, 0.6, 0.1};
  const Eigen::Isometry3d X_BE_sim = robot.framePoseInBase("suction_cup", q);
  const Eigen::Isometry3d X_BE = k.toolPose(sim::toArmConfig(q));
  EXPECT_LT((X_BE.translation() - X_BE_sim.translation()).norm(), 1e-12);
  EXPECT_LT((X_BE.linear() - X_BE_sim.linear()).norm(), 1e-12);
}

}  // namespace
}  // namespace evb::planning
