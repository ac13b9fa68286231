// TrayMap: the height map and blobs the robot builds from its own depth images of the tray.
#include "perception/tray_map.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tests/perception/tray_scene.h"

namespace evb::perception {
namespace {

using test::flatPose;
using test::lookAt;
using test::PlacedPart;
using test::TrayScene;

class TrayMapTest : public ::testing::Test {
 protected:
  TrayMapTest() : scene_(7, EVB_SOURCE_ROOT) {
    for (const auto cls : sim::kAllPartClasses) {
      models_.push_back(ObjectModel::load(defaultModelsDir(EVB_SOURCE_ROOT), cls));
    }
    for (const auto& m : models_) model_pointers_.push_back(&m);
  }

  // The tray of TrayScene: inner faces of its walls at x = +-0.80, y = +-0.60.
  static TrayFloor floor() { return {Eigen::Vector2d::Zero(), {1.6, 1.2}, TrayScene::kFloorZ}; }

  const ObjectModel& model(sim::PartClass cls) const {
    return models_[static_cast<std::size_t>(cls)];
  }

  // A camera 0.7 m above (x, y) looking straight down.
  static Eigen::Isometry3d downAt(double x, double y) {
    return lookAt({x, y - 0.01, TrayScene::kFloorZ + 0.7}, {x, y, TrayScene::kFloorZ});
  }

  TrayMap mapOf(const std::vector<PlacedPart>& parts, const Eigen::Isometry3d& X_WC) {
    TrayMap map(floor());
    const test::TrayView view = scene_.render(parts, X_WC);
    map.integrate(view.frame.depth_m, view.frame.intrinsics, X_WC);
    return map;
  }

  TrayScene scene_;
  std::vector<ObjectModel> models_;
  std::vector<const ObjectModel*> model_pointers_;
};

TEST_F(TrayMapTest, EachClassIsOneBlobOfItsSizeThatOnlyItsClassMayHold) {
  for (const auto cls : sim::kAllPartClasses) {
    SCOPED_TRACE(sim::toString(cls));
    const ObjectModel& m = model(cls);
    const Eigen::Isometry3d X_WO = flatPose(0.1, -0.05, TrayScene::kFloorZ, 0.4);
    const TrayMap map = mapOf({{cls, X_WO}}, downAt(0.1, -0.05));
    const std::vector<TrayBlob> blobs = map.blobs();
    ASSERT_EQ(blobs.size(), 1U);
    const TrayBlob& blob = blobs.front();
    const Eigen::Vector3d extent = m.bbox_max_O - m.bbox_min_O;
    const Eigen::Vector3d centre_W = X_WO * (0.5 * (m.bbox_min_O + m.bbox_max_O));
    EXPECT_NEAR(blob.length_m, std::max(extent.x(), extent.y()), 0.012);
    EXPECT_NEAR(blob.width_m, std::min(extent.x(), extent.y()), 0.012);
    EXPECT_NEAR(blob.top_height_m, extent.z(), 0.006);
    EXPECT_LT((blob.center_W - centre_W.head<2>()).norm(), 0.012);
    // The long side lies along the part's longer axis (0.4 rad in the world), up to a half turn.
    const double long_axis_yaw = 0.4 + (extent.x() >= extent.y() ? 0.0 : M_PI / 2);
    EXPECT_LT(std::abs(std::remainder(blob.yaw_rad - long_axis_yaw, M_PI)), 3.0 * M_PI / 180.0)
        << "blob yaw " << blob.yaw_rad;
    ASSERT_EQ(blob.corners_W.size(), 4U);
    for (const Eigen::Vector2d& corner : blob.corners_W) {
      // Every corner lies half the rectangle's diagonal from its centre.
      EXPECT_NEAR((corner - blob.center_W).norm(), 0.5 * std::hypot(blob.length_m, blob.width_m),
                  1e-6);
    }
    // Only a tall part's shadow (a few millimetres seen from 0.7 m) is left unknown.
    EXPECT_LT(blob.max_length_m - blob.length_m, 0.02);
    EXPECT_LT(blob.max_width_m - blob.width_m, 0.02);
    for (const auto other : sim::kAllPartClasses) {
      EXPECT_EQ(blobMayHold(blob, model(other), model_pointers_), other == cls)
          << "asked for " << sim::toString(other);
    }
    EXPECT_TRUE(blobInView(blob, TrayScene::kFloorZ, downAt(0.1, -0.05), {}, 4.0));
    EXPECT_FALSE(blobInView(blob, TrayScene::kFloorZ, downAt(0.6, 0.3), {}, 4.0));
  }
}

TEST_F(TrayMapTest, ModulesThreeCentimetresApartAreTwoBlobs) {
  const auto module = sim::PartClass::kBatteryModule;
  const TrayMap map = mapOf({{module, flatPose(-0.13, 0.0, TrayScene::kFloorZ, M_PI / 2)},
                             {module, flatPose(0.123, 0.0, TrayScene::kFloorZ, M_PI / 2)}},
                            lookAt({0.0, -0.45, 1.3}, {0.0, 0.0, TrayScene::kFloorZ}));
  const std::vector<TrayBlob> blobs = map.blobs();
  ASSERT_EQ(blobs.size(), 2U);
  for (const TrayBlob& blob : blobs) {
    EXPECT_TRUE(blobMayHold(blob, model(module), model_pointers_));
    EXPECT_FALSE(blobMayHold(blob, model(sim::PartClass::kLBracket), model_pointers_));
  }
}

TEST_F(TrayMapTest, APartHalfOutOfViewIsAnIncompleteBlobOfTheTallEnoughClasses) {
  // Plate A's centre at the image's left edge: half of it is never seen.
  const Eigen::Isometry3d X_WC = downAt(0.0, 0.0);
  const double edge_x = -0.7 * 320.0 / 614.0;
  const TrayMap map =
      mapOf({{sim::PartClass::kCoverPlateA, flatPose(edge_x, 0.0, TrayScene::kFloorZ, 0.0)}}, X_WC);
  const std::vector<TrayBlob> blobs = map.blobs();
  ASSERT_EQ(blobs.size(), 1U);
  EXPECT_FALSE(blobs[0].complete);
  EXPECT_TRUE(std::isinf(blobs[0].max_length_m));
  EXPECT_TRUE(blobMayHold(blobs[0], model(sim::PartClass::kCoverPlateA), model_pointers_));
  EXPECT_TRUE(blobMayHold(blobs[0], model(sim::PartClass::kCoverPlateB), model_pointers_));
  // 3 mm is too low for a module or a bracket, however much of it is hidden.
  EXPECT_FALSE(blobMayHold(blobs[0], model(sim::PartClass::kBatteryModule), model_pointers_));
  EXPECT_FALSE(blobMayHold(blobs[0], model(sim::PartClass::kLBracket), model_pointers_));
}

TEST_F(TrayMapTest, TheFloorSeenIsObservedAndAPartTakenAwayIsCleared) {
  const Eigen::Isometry3d X_WC = downAt(-0.3, 0.1);
  const Eigen::Isometry3d X_WO = flatPose(-0.3, 0.1, TrayScene::kFloorZ, 1.0);
  TrayMap map = mapOf({{sim::PartClass::kLBracket, X_WO}}, X_WC);
  const sim::CameraIntrinsics K;
  EXPECT_GT(map.observedFraction(), 0.1);
  EXPECT_LT(map.observedFraction(), 0.6);
  EXPECT_LT(map.unobservedAreaInView(X_WC, K, 20.0), 0.005);
  EXPECT_GT(map.unobservedAreaInView(downAt(0.5, -0.3), K, 20.0), 0.2);
  ASSERT_EQ(map.blobs().size(), 1U);
  map.clearPart(X_WO, model(sim::PartClass::kLBracket), 0.02);
  EXPECT_TRUE(map.blobs().empty());
}

TEST_F(TrayMapTest, AnEmptyTrayHasNoBlobs) {
  // TrayScene renders at least one part: this one lies out of sight, under the floor.
  const TrayMap map = mapOf({{sim::PartClass::kCoverPlateB, flatPose(0.0, 0.0, -1.0, 0.0)}},
                            lookAt({0.2, -0.9, 1.2}, {0.2, -0.1, TrayScene::kFloorZ}));
  EXPECT_TRUE(map.blobs().empty());
  EXPECT_GT(map.observedFraction(), 0.1);
}

TEST_F(TrayMapTest, ADepthImageOfTheWrongSizeIsRefusedWithBothSizes) {
  TrayMap map(floor());
  try {
    map.integrate(std::vector<float>(10, 1.0F), sim::CameraIntrinsics{}, downAt(0, 0));
    FAIL() << "no error";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("10 pixels"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("307200"), std::string::npos) << error.what();
  }
}

TEST_F(TrayMapTest, ABracketCutByItsLegsShadowIsAlsoOneJoinedBlob) {
  // Seen from the leg's outer side, the leg hides the base along the fold: leg and base are two
  // regions with only never-observed cells between them, and one joined blob of the bracket's size.
  const auto bracket = sim::PartClass::kLBracket;
  const TrayMap map =
      mapOf({{bracket, flatPose(0.1, -0.05, TrayScene::kFloorZ, 0.0)}},
            lookAt({0.1, -0.35, TrayScene::kFloorZ + 0.7}, {0.1, -0.05, TrayScene::kFloorZ}));
  const std::vector<TrayBlob> blobs = map.blobs();
  int joined = 0;
  for (const TrayBlob& blob : blobs) {
    if (!blob.joined) {
      EXPECT_FALSE(blobMayHold(blob, model(bracket), model_pointers_));
      continue;
    }
    ++joined;
    EXPECT_TRUE(blobMayHold(blob, model(bracket), model_pointers_));
    EXPECT_NEAR(blob.length_m, 0.15, 0.012);
    EXPECT_NEAR(blob.width_m, 0.06, 0.012);
  }
  EXPECT_EQ(joined, 1);
  EXPECT_EQ(blobs.size(), 3U);
}

TEST_F(TrayMapTest, ABracketsLegAcrossTwoCellsStillStandsAtItsHeight) {
  // Seen from its outer side, the leg's side face (floor to top) puts many pixels in the cells
  // under the leg's 4 mm top, and when the top lies across two cells each holds only half of the
  // top's pixels: their mean read ~35 mm of the 60, too low for any blob to hold a bracket.
  const auto bracket = sim::PartClass::kLBracket;
  // The map's rows start at y = -0.59 every 5 mm; the leg's outer face is 30 mm from the centre.
  for (const double across : {0.0, 0.0025}) {
    const Eigen::Vector2d at(0.1, -0.05 - across);
    for (const double height : {0.35, 0.5, 0.65}) {
      for (const double distance : {0.4, 0.7}) {
        const TrayMap map = mapOf({{bracket, flatPose(at.x(), at.y(), TrayScene::kFloorZ, 0.0)}},
                                  lookAt({at.x(), at.y() - distance, TrayScene::kFloorZ + height},
                                         {at.x(), at.y(), TrayScene::kFloorZ}));
        double top = 0.0;
        bool holds = false;
        for (const TrayBlob& blob : map.blobs()) {
          if ((blob.center_W - at).norm() > 0.04) continue;
          top = std::max(top, blob.top_height_m);
          holds = holds || blobMayHold(blob, model(bracket), model_pointers_);
        }
        SCOPED_TRACE(::testing::Message() << "leg " << 1e3 * across << " mm across, camera "
                                          << height << " m up, " << distance << " m out");
        EXPECT_NEAR(top, 0.06, 0.004);
        EXPECT_TRUE(holds);
      }
    }
  }
}

}  // namespace
}  // namespace evb::perception
