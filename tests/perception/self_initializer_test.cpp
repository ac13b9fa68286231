// SelfInitializer: the robot's own pose hypotheses on rendered tray views, judged by the gate.
#include "perception/self_initializer.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/perception/tray_scene.h"

namespace evb::perception {
namespace {

using test::flatPose;
using test::lookAt;
using test::PlacedPart;
using test::TrayScene;

constexpr double kDeg = M_PI / 180.0;

// The tracker's yaw on the small bracket is about a degree off under the shaded camera (its thin
// leg carries most of its edges); the other classes are within a tenth of that.
double rotationTolerance(sim::PartClass cls) {
  return (cls == sim::PartClass::kLBracket ? 1.6 : 0.5) * kDeg;
}

class SelfInitializerTest : public ::testing::Test {
 protected:
  SelfInitializerTest()
      : scene_(11, EVB_SOURCE_ROOT),
        tracker_(defaultModelsDir(EVB_SOURCE_ROOT)),
        self_init_(tracker_) {}

  static TrayFloor floor() { return {Eigen::Vector2d::Zero(), {1.6, 1.2}, TrayScene::kFloorZ}; }

  // A camera `height` above (x, y), looking down a little obliquely, as from a view point.
  static Eigen::Isometry3d cameraAbove(double x, double y, double height = 0.75) {
    return lookAt({x - 0.15, y - 0.25, TrayScene::kFloorZ + height}, {x, y, TrayScene::kFloorZ});
  }

  struct Outcome {
    SelfInitResult result;
    test::TrayView view;
  };

  Outcome run(const std::vector<PlacedPart>& parts, const Eigen::Isometry3d& X_WC,
              sim::PartClass asked) {
    Outcome out{{}, scene_.render(parts, X_WC)};
    TrayMap map(floor());
    map.integrate(out.view.frame.depth_m, out.view.frame.intrinsics, X_WC);
    out.result = self_init_.initialise(out.view.frame, X_WC, map, asked);
    return out;
  }

  // The part of `parts` of the asked class nearest to the accepted pose, and the error to it.
  std::array<double, 2> errorToNearest(const std::vector<PlacedPart>& parts, sim::PartClass cls,
                                       const Eigen::Isometry3d& X_WO) const {
    std::array<double, 2> best{1e9, 1e9};
    for (const PlacedPart& p : parts) {
      if (p.part_class != cls) continue;
      const auto e = poseError(tracker_.model(cls), X_WO, p.X_WO);
      if (e[0] < best[0]) best = e;
    }
    return best;
  }

  TrayScene scene_;
  Tracker tracker_;
  SelfInitializer self_init_;
};

TEST_F(SelfInitializerTest, FindsEachClassTurnedToAnyYaw) {
  for (const auto cls : sim::kAllPartClasses) {
    for (const double yaw_deg : {0.0, 37.0, 90.0, 161.0, 243.0}) {
      SCOPED_TRACE(std::string(sim::toString(cls)) + " yaw " + std::to_string(yaw_deg));
      const std::vector<PlacedPart> parts{
          {cls, flatPose(0.05, 0.02, TrayScene::kFloorZ, yaw_deg * kDeg)}};
      const double height = cls == sim::PartClass::kCoverPlateA ? 1.0 : 0.75;
      const Outcome out = run(parts, cameraAbove(0.05, 0.02, height), cls);
      ASSERT_TRUE(out.result.accepted) << out.result.reason;
      const auto e = errorToNearest(parts, cls, out.result.X_WO);
      // Within the 5 mm a wrong pose starts at: a battery module's is sometimes ~4 mm off on the
      // shaded camera (the bench's median is 0.2 mm).
      EXPECT_LT(e[0], 0.005);
      EXPECT_LT(e[1], rotationTolerance(cls));
      EXPECT_GE(out.result.tracked, 1);
    }
  }
}

TEST_F(SelfInitializerTest, TheBracketsLegSideIsResolvedEitherWay) {
  // The bracket has no half-turn symmetry: the hypothesis with the leg on the wrong side must
  // lose, whichever side the leg is on.
  for (const double yaw_deg : {20.0, 200.0}) {
    SCOPED_TRACE(yaw_deg);
    const std::vector<PlacedPart> parts{
        {sim::PartClass::kLBracket, flatPose(-0.1, 0.1, TrayScene::kFloorZ, yaw_deg * kDeg)}};
    const Outcome out = run(parts, cameraAbove(-0.1, 0.1), sim::PartClass::kLBracket);
    ASSERT_TRUE(out.result.accepted) << out.result.reason;
    const auto e = errorToNearest(parts, sim::PartClass::kLBracket, out.result.X_WO);
    EXPECT_LT(e[0], 0.002);
    EXPECT_LT(e[1], rotationTolerance(sim::PartClass::kLBracket));
  }
}

TEST_F(SelfInitializerTest, APartBesideADistractorOfAnotherClassIsTheOneFound) {
  const std::vector<PlacedPart> parts{
      {sim::PartClass::kCoverPlateB, flatPose(0.0, 0.0, TrayScene::kFloorZ, 10 * kDeg)},
      {sim::PartClass::kBatteryModule, flatPose(0.0, 0.31, TrayScene::kFloorZ, 0.0)},
      {sim::PartClass::kLBracket, flatPose(0.26, 0.0, TrayScene::kFloorZ, 80 * kDeg)}};
  for (const auto cls :
       {sim::PartClass::kCoverPlateB, sim::PartClass::kBatteryModule, sim::PartClass::kLBracket}) {
    SCOPED_TRACE(sim::toString(cls));
    const Outcome out = run(parts, cameraAbove(0.05, 0.1, 0.9), cls);
    ASSERT_TRUE(out.result.accepted) << out.result.reason;
    const auto e = errorToNearest(parts, cls, out.result.X_WO);
    EXPECT_LT(e[0], 0.002);
    EXPECT_LT(e[1], rotationTolerance(cls));
  }
}

TEST_F(SelfInitializerTest, AClassNotOnTheTrayIsNotFound) {
  // A plate B is near a battery module in size, and a plate A's footprint would hold it: neither
  // may pass for the other.
  const std::vector<PlacedPart> parts{
      {sim::PartClass::kCoverPlateA, flatPose(0.0, 0.0, TrayScene::kFloorZ, 30 * kDeg)},
      {sim::PartClass::kBatteryModule, flatPose(0.45, 0.2, TrayScene::kFloorZ, 0.0)}};
  for (const auto cls : {sim::PartClass::kCoverPlateB, sim::PartClass::kLBracket}) {
    SCOPED_TRACE(sim::toString(cls));
    const Outcome out = run(parts, cameraAbove(0.2, 0.1, 1.0), cls);
    EXPECT_FALSE(out.result.accepted);
    EXPECT_FALSE(out.result.reason.empty());
  }
}

TEST_F(SelfInitializerTest, TheGateRejectsAWrongClassHypothesis) {
  // Forced through the tracker: a plate B hypothesis on a battery module of nearly its size.
  const std::vector<PlacedPart> parts{
      {sim::PartClass::kBatteryModule, flatPose(0.0, 0.0, TrayScene::kFloorZ, 0.2)}};
  const Eigen::Isometry3d X_WC = cameraAbove(0.0, 0.0);
  const test::TrayView view = scene_.render(parts, X_WC);
  const ObjectModel& plate_b = tracker_.model(sim::PartClass::kCoverPlateB);
  const Eigen::Isometry3d X_CO = X_WC.inverse() * parts[0].X_WO;
  std::vector<ImagePoint> points;
  for (const InitPoint& p : plate_b.init_points) {
    points.push_back(project(view.frame.intrinsics, X_CO * p.p_O));
  }
  const TrackResult r = tracker_.track(view.frame, sim::PartClass::kCoverPlateB, points);
  EXPECT_FALSE(r.accepted()) << "a plate B accepted on a battery module";
}

TEST_F(SelfInitializerTest, APartCutByTheImageEdgeIsLeftForAnotherViewNeverMisplaced) {
  for (const auto cls : sim::kAllPartClasses) {
    SCOPED_TRACE(sim::toString(cls));
    const std::vector<PlacedPart> parts{{cls, flatPose(0.0, 0.0, TrayScene::kFloorZ, 0.3)}};
    // Look 0.3-0.4 m beside the part: it lies across the image's edge.
    const Eigen::Isometry3d X_WC =
        lookAt({0.33, 0.0, TrayScene::kFloorZ + 0.55}, {0.36, 0.0, TrayScene::kFloorZ});
    const Outcome out = run(parts, X_WC, cls);
    if (out.result.accepted) {
      const auto e = errorToNearest(parts, cls, out.result.X_WO);
      EXPECT_LT(e[0], 0.005) << "a wrong pose accepted";
      EXPECT_LT(e[1], 2.0 * kDeg);
    } else {
      EXPECT_FALSE(out.result.reason.empty());
    }
  }
}

TEST_F(SelfInitializerTest, TouchingPartsMergedIntoOneBlobAreFoundByTheirCorners) {
  // Two battery modules side by side with 3 mm between them: the map cannot split them.
  const std::vector<PlacedPart> parts{
      {sim::PartClass::kBatteryModule, flatPose(0.0, -0.113, TrayScene::kFloorZ, 0.0)},
      {sim::PartClass::kBatteryModule, flatPose(0.0, 0.113, TrayScene::kFloorZ, 0.0)}};
  const Outcome out = run(parts, cameraAbove(0.0, 0.0, 0.9), sim::PartClass::kBatteryModule);
  ASSERT_TRUE(out.result.accepted) << out.result.reason;
  const auto e = errorToNearest(parts, sim::PartClass::kBatteryModule, out.result.X_WO);
  EXPECT_LT(e[0], 0.002);
  EXPECT_LT(e[1], rotationTolerance(sim::PartClass::kBatteryModule));
}

TEST_F(SelfInitializerTest, BracketsInAGridOneCentimetreApartAreFoundOneByOne) {
  // As a pack's brackets lie: 2 x 2, 1 cm between their ends and 3 cm between their sides; the
  // legs' shadows hide floor between them. Each found bracket leaves the tray before the next.
  std::vector<PlacedPart> parts;
  for (const double x : {0.0, 0.16}) {
    for (const double y : {0.0, 0.09}) {
      parts.push_back({sim::PartClass::kLBracket, flatPose(x, y, TrayScene::kFloorZ, 0.0)});
    }
  }
  // Two view points, as the robot's search has: a bracket hidden behind a leg from one is seen
  // from the other.
  const Eigen::Isometry3d views[] = {
      cameraAbove(0.08, 0.045, 0.8),
      lookAt({0.25, 0.35, TrayScene::kFloorZ + 0.8}, {0.08, 0.045, TrayScene::kFloorZ})};
  for (int found = 0; found < 4; ++found) {
    SCOPED_TRACE(found);
    Outcome out = run(parts, views[0], sim::PartClass::kLBracket);
    if (!out.result.accepted) out = run(parts, views[1], sim::PartClass::kLBracket);
    ASSERT_TRUE(out.result.accepted)
        << out.result.reason << " (" << out.result.hypotheses << " hypotheses)";
    const auto e = errorToNearest(parts, sim::PartClass::kLBracket, out.result.X_WO);
    EXPECT_LT(e[0], 0.002);
    EXPECT_LT(e[1], rotationTolerance(sim::PartClass::kLBracket));
    // Take the found bracket away.
    std::size_t nearest = 0;
    double best = 1e9;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const double d = (parts[i].X_WO.translation() - out.result.X_WO.translation()).norm();
      if (d < best) {
        best = d;
        nearest = i;
      }
    }
    parts.erase(parts.begin() + static_cast<long>(nearest));
    if (parts.empty()) break;
  }
}

}  // namespace
}  // namespace evb::perception
