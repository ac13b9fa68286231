// SimulatedOperator: seeded determinism, the noise it promises, the reaction time and its faults.
#include "perception/simulated_operator.h"

#include <gtest/gtest.h>

#include <cmath>

#include "perception/perception_error.h"
#include "tests/perception/tray_scene.h"

namespace evb::perception {
namespace {

const std::string kModels = defaultModelsDir(EVB_SOURCE_ROOT);

Eigen::Isometry3d viewOfPart() {
  const Eigen::Isometry3d X_WC = test::lookAt({0.05, -0.3, 1.2}, {0.0, 0.0, 0.55});
  return X_WC.inverse() * test::flatPose(0.0, 0.0, 0.55, 0.3);
}

TEST(SimulatedOperatorTest, SameSeedSameClicksOtherSeedOtherClicks) {
  const auto model = ObjectModel::load(kModels, sim::PartClass::kBatteryModule);
  const sim::CameraIntrinsics K;
  OperatorConfig config;
  config.fault_probability = 0.3;
  SimulatedOperator a(42, config), b(42, config), c(43, config);
  for (int i = 0; i < 20; ++i) {
    const auto x = a.click(model, viewOfPart(), K);
    const auto y = b.click(model, viewOfPart(), K);
    const auto z = c.click(model, viewOfPart(), K);
    ASSERT_EQ(x.points.size(), y.points.size());
    EXPECT_EQ(x.fault, y.fault);
    for (std::size_t k = 0; k < x.points.size(); ++k) {
      EXPECT_EQ(x.points[k].u, y.points[k].u);
      EXPECT_EQ(x.points[k].v, y.points[k].v);
    }
    EXPECT_TRUE(z.points.size() != x.points.size() || z.points[0].u != x.points[0].u);
  }
}

TEST(SimulatedOperatorTest, CleanClicksAreTheProjectionPlusTwoPixelNoise) {
  const auto model = ObjectModel::load(kModels, sim::PartClass::kLBracket);
  const sim::CameraIntrinsics K;
  SimulatedOperator op(5);
  EXPECT_EQ(op.config().pixel_sigma, 2.0);
  const Eigen::Isometry3d X_CO = viewOfPart();
  double sum = 0.0, sum_sq = 0.0;
  int n = 0;
  for (int i = 0; i < 400; ++i) {
    const auto answer = op.click(model, X_CO, K);
    EXPECT_EQ(answer.fault, OperatorFault::kNone);
    EXPECT_EQ(answer.reaction_time_s, 8.0);
    ASSERT_EQ(answer.points.size(), model.init_points.size());
    for (std::size_t k = 0; k < answer.points.size(); ++k) {
      const ImagePoint truth = project(K, X_CO * model.init_points[k].p_O);
      for (const double e : {answer.points[k].u - truth.u, answer.points[k].v - truth.v}) {
        sum += e;
        sum_sq += e * e;
        ++n;
      }
    }
  }
  EXPECT_NEAR(sum / n, 0.0, 0.1);
  EXPECT_NEAR(std::sqrt(sum_sq / n), 2.0, 0.1);
}

TEST(SimulatedOperatorTest, FaultsChangeTheAnswerTheWayTheySay) {
  const auto model = ObjectModel::load(kModels, sim::PartClass::kCoverPlateB);
  const sim::CameraIntrinsics K;
  OperatorConfig config;
  config.pixel_sigma = 0.0;
  config.reaction_time_s = 3.5;
  SimulatedOperator op(11, config);
  const Eigen::Isometry3d X_CO = viewOfPart();
  const auto clean = op.clickWithFault(model, X_CO, K, OperatorFault::kNone);
  EXPECT_EQ(clean.reaction_time_s, 3.5);
  const auto missing = op.clickWithFault(model, X_CO, K, OperatorFault::kMissingPoint);
  EXPECT_EQ(missing.points.size(), clean.points.size() - 1);
  const auto swapped = op.clickWithFault(model, X_CO, K, OperatorFault::kWrongOrder);
  int moved = 0;
  for (std::size_t k = 0; k < clean.points.size(); ++k) {
    moved += std::hypot(swapped.points[k].u - clean.points[k].u,
                        swapped.points[k].v - clean.points[k].v) > 1.0;
  }
  EXPECT_EQ(moved, 2);
  const auto far = op.clickWithFault(model, X_CO, K, OperatorFault::kFarFromCorners);
  for (std::size_t k = 0; k < clean.points.size(); ++k) {
    const double d =
        std::hypot(far.points[k].u - clean.points[k].u, far.points[k].v - clean.points[k].v);
    EXPECT_GE(d, 14.9);
    EXPECT_LE(d, 40.1);
  }
  // On a decoy of another class the clicks land on the decoy's corresponding corners.
  const auto module = ObjectModel::load(kModels, sim::PartClass::kBatteryModule);
  const Eigen::Isometry3d X_CD = X_CO * Eigen::Translation3d(0.03, 0.02, 0.0);
  const auto wrong =
      op.clickWithFault(model, X_CO, K, OperatorFault::kWrongPart, {{&module, X_CD}});
  const Eigen::Isometry3d X_CD_labelled = SimulatedOperator::labelledPose(module, X_CD);
  const ImagePoint corner = project(K, X_CD_labelled * module.init_points[0].p_O);
  EXPECT_NEAR(wrong.points[0].u, corner.u, 1e-6);
  EXPECT_NEAR(wrong.points[0].v, corner.v, 1e-6);
  // With probability 1 every answer has a fault.
  config.fault_probability = 1.0;
  SimulatedOperator faulty(2, config);
  for (int i = 0; i < 10; ++i) EXPECT_NE(faulty.click(model, X_CO, K).fault, OperatorFault::kNone);
  config.fault_probability = 1.5;
  EXPECT_THROW(SimulatedOperator(1, config), PerceptionError);
}

TEST(SimulatedOperatorTest, SymmetricPartsAreLabelledFromTheLongSideNearestTheCamera) {
  const auto model = ObjectModel::load(kModels, sim::PartClass::kBatteryModule);
  for (const double yaw : {0.0, M_PI}) {
    const Eigen::Isometry3d X_WC = test::lookAt({0.0, -0.5, 1.1}, {0.0, 0.0, 0.55});
    const Eigen::Isometry3d X_CO = X_WC.inverse() * test::flatPose(0.0, 0.0, 0.55, yaw);
    const Eigen::Isometry3d X = SimulatedOperator::labelledPose(model, X_CO);
    // Points 1-2 (the -y long side in O) are on the camera's side (-y of W) whatever the yaw.
    const Eigen::Vector3d p1_W = X_WC * X * model.init_points[0].p_O;
    EXPECT_LT(p1_W.y(), 0.0) << "yaw " << yaw;
  }
}

}  // namespace
}  // namespace evb::perception
