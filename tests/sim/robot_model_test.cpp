// The robot model read from the URDF and kmr_iiwa.json, and the part catalogue.
#include "sim/robot_model.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <fstream>

#include "sim/part_catalog.h"
#include "tests/sim/world_test_util.h"

namespace evb::sim {
namespace {

TEST(RobotModel, UrdfLoadsWithTheIiwaJointsAndLimits) {
  const RobotModel& r = testing::assets("mini").robot;
  ASSERT_EQ(r.armJoints().size(), 7u);
  const double deg = M_PI / 180.0;
  const double pos[7] = {170, 120, 170, 120, 170, 120, 175};
  const double vel[7] = {85, 85, 100, 75, 130, 135, 135};
  auto lo = r.armLower(), hi = r.armUpper(), vmax = r.armMaxVelocity();
  for (int j = 0; j < 7; ++j) {
    EXPECT_EQ(r.armJoints()[j], "iiwa_joint_" + std::to_string(j + 1));
    EXPECT_NEAR(hi[j], pos[j] * deg, 1e-4);
    EXPECT_NEAR(lo[j], -pos[j] * deg, 1e-4);
    EXPECT_NEAR(vmax[j], vel[j] * deg, 1e-3);
    EXPECT_EQ(r.links()[r.armJointLink(j)].joint_type, RobotLink::JointType::kRevolute);
  }
  EXPECT_EQ(r.links().front().name, "base_link");
  EXPECT_NEAR(r.link("base_link").mass_kg, 390.0, 1e-9);
  EXPECT_DOUBLE_EQ(r.baseLimits().max_linear_speed_mps, 0.9);
  EXPECT_DOUBLE_EQ(r.gripper().payload_kg, 10.0);
  // Frames where the KMR iiwa has them: the arm's base 0.70 m up on the platform, the suction
  // plane 0.09 m out from the flange.
  std::vector<double> zero(7, 0.0);
  Eigen::Isometry3d X_B0 = r.framePoseInBase("iiwa_link_0", zero);
  EXPECT_LT((X_B0.translation() - Eigen::Vector3d(0.363, -0.184, 0.70)).norm(), 1e-9);
  Eigen::Isometry3d X_FE =
      r.framePoseInBase("iiwa_flange", zero).inverse() * r.framePoseInBase("suction_cup", zero);
  EXPECT_LT((X_FE.translation() - Eigen::Vector3d(0, 0, 0.09)).norm(), 1e-9);
  // Straight up at q = 0: flange at 0.70 + 0.36 + 0.42 + 0.40 + 0.126 + 0.045 - ... above the
  // floor.
  EXPECT_NEAR(r.framePoseInBase("iiwa_flange", zero).translation().z(), 0.70 + 1.306, 1e-6);
  ASSERT_EQ(r.lasers().size(), 2u);
  EXPECT_LT((r.lasers()[0].X_BL.translation() - Eigen::Vector3d(0.464, -0.256, 0.117)).norm(),
            1e-9);
  EXPECT_NEAR(std::atan2(r.lasers()[0].X_BL.linear()(1, 0), r.lasers()[0].X_BL.linear()(0, 0)),
              -M_PI / 4, 1e-9);
  EXPECT_EQ(r.camera().intrinsics.width, 640);
}

TEST(PartCatalog, MassesFollowFromSizeAndMaterial) {
  const PartCatalog& c = testing::assets("mini").catalog;
  EXPECT_NEAR(c.at(PartClass::kCoverPlateA).mass_kg, 0.50 * 0.35 * 0.003 * 2700, 1e-9);
  EXPECT_NEAR(c.at(PartClass::kBatteryModule).mass_kg, 3.8, 1e-9);
  EXPECT_NEAR(c.at(PartClass::kLBracket).mass_kg,
              (0.15 * 0.06 * 0.004 + 0.15 * 0.004 * 0.056) * 7850, 1e-9);
  for (PartClass pc : kAllPartClasses) {
    const PartClassSpec& s = c.at(pc);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(s.inertia_com_kgm2);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0) << toString(pc);
    EXPECT_NEAR(s.bbox_min_O_m.z(), 0.0, 1e-12);  // O at the bottom face
  }
  // The bracket's centre of mass is shifted towards its upright leg (-y) and up.
  EXPECT_LT(c.at(PartClass::kLBracket).com_O_m.y(), -0.005);
  EXPECT_GT(c.at(PartClass::kLBracket).com_O_m.z(), 0.01);
}

TEST(PartCatalog, MissingClassIsReported) {
  std::string path = ::testing::TempDir() + "bad_catalog.json";
  std::ofstream(path) << R"({"classes": {"cover_plate_a": {"material": "aluminium",
    "density_kgpm3": 2700, "boxes": [{"center_m": [0,0,0.0015], "size_m": [0.5,0.35,0.003]}],
    "grasp_face": {"center_m": [0,0,0.003], "size_m": [0.5,0.35]}, "color": [1,1,1]}}})";
  try {
    PartCatalog::load(path);
    FAIL() << "loaded";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("/classes"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cover_plate_b"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace evb::sim
