// CollisionModel: allowed adjacent links, self-collision, the world, the safety margin, the held
// part and ignored bodies, on the arm test scene.
#include <gtest/gtest.h>

#include <random>

#include "tests/planning/arm_fixture.h"

namespace evb::planning {
namespace {

using testing::testGeometry;
using testing::testKinematics;

class ArmCollision : public ::testing::Test {
 protected:
  ArmCollision() : scene_(testing::makeArmTestScene(testGeometry())), model_(testKinematics()) {
    model_.setScene(scene_.scene);
    model_.setBasePose(scene_.grasp_base_poses[1]);  // bottom side, shoulder at x = 0
  }
  int tableId() const { return scene_.scene.bodies[0].id; }
  testing::ArmTestScene scene_;
  CollisionModel model_;
};

TEST_F(ArmCollision, StraightUpHomeAndLookAtTableAreFree) {
  EXPECT_TRUE(model_.isValid(ArmConfig::Zero()));
  ArmConfig home;
  home << 0.0, -0.5, 0.0, 1.6, 0.0, -1.0, 0.0;  // kmr_iiwa.json arm.home_rad
  EXPECT_TRUE(model_.isValid(home));
  for (const auto& base : scene_.grasp_base_poses) {
    model_.setBasePose(base);
    EXPECT_TRUE(model_.isValid(testing::lookAtTable(scene_)));
  }
  // 11 robot shapes; pairs one joint apart (and rigidly joined ones) are allowed.
  EXPECT_GT(model_.selfCollisionPairCount(), 20);
  EXPECT_LT(model_.selfCollisionPairCount(), 11 * 10 / 2);
}

TEST_F(ArmCollision, FindsSelfCollisionsBetweenNonAdjacentLinks) {
  CollisionModel bare(testKinematics());  // no world: only self-collision remains
  std::mt19937 rng(5);
  const ArmLimits& lim = testKinematics().limits();
  int self_hits = 0;
  for (int i = 0; i < 3000; ++i) {
    ArmConfig q;
    for (int j = 0; j < kArmDof; ++j)
      q[j] = std::uniform_real_distribution<double>(lim.lower_rad[j], lim.upper_rad[j])(rng);
    const auto contact = bare.findContact(q);
    if (!contact) continue;
    ++self_hits;
    EXPECT_FALSE(bare.isValid(q));
    EXPECT_NE(contact->a, contact->b);
  }
  // Folding the iiwa onto itself or onto the base happens for a good share of random configs.
  EXPECT_GT(self_hits, 100);
  EXPECT_LT(self_hits, 2900);
}

TEST_F(ArmCollision, CupPushedIntoTheTrayHitsTheTableUnlessItIsIgnored) {
  const ArmConfig look = testing::lookAtTable(scene_);
  CheckOptions none;
  none.check_self = false;
  none.use_margin = false;
  const IkResult below = model_.kinematics().solveIk(
      model_.X_WB().inverse() * testing::cupDownAt({0.22, -0.45, 0.53}), look);
  ASSERT_TRUE(below.ok);
  const auto contact = model_.findContact(below.q, none);
  ASSERT_TRUE(contact.has_value());
  EXPECT_EQ(contact->b, "table");
  none.ignored_body_ids = {tableId()};
  EXPECT_TRUE(model_.isValid(below.q, none));
}

TEST_F(ArmCollision, MarginSeparatesNearFromTouching) {
  const ArmConfig look = testing::lookAtTable(scene_);
  const auto& kin = model_.kinematics();
  // An empty spot of the tray floor (top at 0.55): cup tip 5 mm above it, then 20 mm.
  const IkResult near =
      kin.solveIk(model_.X_WB().inverse() * testing::cupDownAt({0.22, -0.45, 0.555}), look);
  ASSERT_TRUE(near.ok);
  CheckOptions contact_only;
  contact_only.use_margin = false;
  EXPECT_FALSE(model_.isValid(near.q));
  EXPECT_TRUE(model_.isValid(near.q, contact_only));
  EXPECT_NEAR(model_.worldClearance(near.q), 0.005, 1e-3);
  const IkResult far =
      kin.solveIk(model_.X_WB().inverse() * testing::cupDownAt({0.22, -0.45, 0.57}), near.q);
  ASSERT_TRUE(far.ok);
  EXPECT_TRUE(model_.isValid(far.q));
  EXPECT_NEAR(model_.worldClearance(far.q), 0.020, 1e-3);
}

TEST_F(ArmCollision, HeldPartCountsAgainstTheWorld) {
  const ArmConfig look = testing::lookAtTable(scene_);
  const auto& module = testGeometry().at(sim::PartClass::kBatteryModule);
  // Cup 2 cm above the floor: a held 3.5 cm module would be 1.5 cm inside it.
  const IkResult q = model_.kinematics().solveIk(
      model_.X_WB().inverse() * testing::cupDownAt({0.22, -0.45, 0.57}), look);
  ASSERT_TRUE(q.ok);
  ASSERT_TRUE(model_.isValid(q.q));
  Eigen::Isometry3d X_EO = Eigen::Isometry3d::Identity();
  X_EO.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  X_EO.translation() = Eigen::Vector3d(0, 0, module.height_m);  // top face on the cup
  model_.attachPart(module.shapes_O, X_EO);
  EXPECT_TRUE(model_.holdsPart());
  EXPECT_GT(model_.heldPartRadius(), 0.15);
  EXPECT_FALSE(model_.isValid(q.q));
  CheckOptions no_part;
  no_part.check_held_part = false;
  EXPECT_TRUE(model_.isValid(q.q, no_part));
  model_.detachPart();
  EXPECT_TRUE(model_.isValid(q.q));
}

TEST_F(ArmCollision, PartsOnTheTrayAreObstaclesUnlessIgnored) {
  const auto& part = scene_.parts[0];                                   // battery_module_1
  const Eigen::Vector3d top = part.X_WO * Eigen::Vector3d(0, 0, 0.02);  // inside the module
  const IkResult q = model_.kinematics().solveIk(model_.X_WB().inverse() * testing::cupDownAt(top),
                                                 testing::lookAtTable(scene_));
  ASSERT_TRUE(q.ok);
  CheckOptions check;
  check.use_margin = false;
  const auto contact = model_.findContact(q.q, check);
  ASSERT_TRUE(contact.has_value());
  EXPECT_EQ(contact->b, part.id);
  check.ignored_body_ids = {part.body_id};
  EXPECT_TRUE(model_.isValid(q.q, check));
}

}  // namespace
}  // namespace evb::planning
