// The contact geometry under the world's compliant contact: sample points, depths and normals.
#include "sim/detail/contact_model.h"

#include <gtest/gtest.h>

namespace evb::sim::detail {
namespace {

Shape box(double x, double y, double z) {
  Shape s;
  s.kind = Shape::Kind::kBox;
  s.half_extents_m = 0.5 * Eigen::Vector3d(x, y, z);
  s.X_BS.translation() = Eigen::Vector3d(0, 0, z / 2);  // like a part: origin at the bottom face
  return s;
}

Eigen::Isometry3d at(double x, double y, double z) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

TEST(ContactModel, PlateSinkingIntoAnIdenticalPlateIsPushedBackUp) {
  Collider plate = Collider::fromShapes({box(0.5, 0.35, 0.003)}, 0.04);
  std::vector<ContactPoint> pts;
  // Upper plate 1 mm into the lower one, same footprint.
  Eigen::Isometry3d X_upper = at(0, 0, 0.002), X_lower = at(0, 0, 0);
  findContacts(plate, X_upper, X_upper * Eigen::Vector3d(0, 0, 0.0015), plate, X_lower,
               X_lower * Eigen::Vector3d(0, 0, 0.0015), true, pts);
  ASSERT_FALSE(pts.empty());
  for (const ContactPoint& c : pts) {
    EXPECT_GT(c.n_W.z(), 0.99);  // force on the upper plate points up
    EXPECT_GT(c.depth, 0.0);
    EXPECT_LT(c.depth, 0.0015);
  }
}

TEST(ContactModel, PartDeeperThanHalfAThinFloorIsStillPushedOut) {
  Collider floor = Collider::fromShapes({box(1.0, 1.0, 0.01)}, 0.04);
  Collider module = Collider::fromShapes({box(0.3, 0.22, 0.035)}, 0.04);
  std::vector<ContactPoint> pts;
  Eigen::Isometry3d X_m = at(0.1, 0, 0.003);  // 7 mm into a 10 mm floor
  findContacts(module, X_m, X_m * Eigen::Vector3d(0, 0, 0.0175), floor, at(0, 0, 0),
               Eigen::Vector3d(0, 0, 0.005), true, pts);
  ASSERT_FALSE(pts.empty());
  for (const ContactPoint& c : pts) EXPECT_GT(c.n_W.z(), 0.99);
}

TEST(ContactModel, SeparatedBodiesHaveNoContact) {
  Collider a = Collider::fromShapes({box(0.3, 0.2, 0.03)}, 0.04);
  std::vector<ContactPoint> pts;
  findContacts(a, at(0, 0, 0.0305), Eigen::Vector3d(0, 0, 0.045), a, at(0, 0, 0),
               Eigen::Vector3d(0, 0, 0.015), true, pts);
  EXPECT_TRUE(pts.empty());
}

}  // namespace
}  // namespace evb::sim::detail
