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

TEST_F(SelfInitializerTest, ABracketSeenFromBehindItsLegIsFound) {
  // From the leg's outer side the leg's shadow hides the floor of the base along the fold: the map
  // shows the leg and the base as two regions, which the map joins into one blob.
  for (const double yaw_deg : {0.0, 63.0, 151.0}) {
    SCOPED_TRACE(yaw_deg);
    const Eigen::Isometry3d X_WO = flatPose(0.1, -0.05, TrayScene::kFloorZ, yaw_deg * kDeg);
    const Eigen::Vector3d outward = X_WO.linear() * Eigen::Vector3d(0.0, -1.0, 0.0);
    const Eigen::Vector3d at = X_WO.translation();
    const Eigen::Isometry3d X_WC = lookAt(at + 0.3 * outward + Eigen::Vector3d(0, 0, 0.7), at);
    const std::vector<PlacedPart> parts{{sim::PartClass::kLBracket, X_WO}};
    const Outcome out = run(parts, X_WC, sim::PartClass::kLBracket);
    ASSERT_TRUE(out.result.accepted) << out.result.reason;
    const auto e = errorToNearest(parts, sim::PartClass::kLBracket, out.result.X_WO);
    EXPECT_LT(e[0], 0.003);
    EXPECT_LT(e[1], rotationTolerance(sim::PartClass::kLBracket));
  }
}

TEST_F(SelfInitializerTest, APartOneCentimetreFromANeighbourIsFoundNotPulledOntoIt) {
  // A neighbour's edge 1-1.5 cm away lies within the moving edges' search: unmasked, the tracker
  // can settle 5-10 mm off, on the neighbour's side (the bench's views). (A bracket 1 cm from a
  // module's side merges with it into one blob in which it lies at no corner: no hypothesis, not
  // yet handled.)
  const struct {
    sim::PartClass part, neighbour;
    double across_m;  // between their centres
  } cases[] = {
      {sim::PartClass::kBatteryModule, sim::PartClass::kCoverPlateA, 0.1115 + 0.01 + 0.175},
      {sim::PartClass::kLBracket, sim::PartClass::kCoverPlateB, 0.03 + 0.01 + 0.125},
      {sim::PartClass::kLBracket, sim::PartClass::kBatteryModule, -(0.03 + 0.015 + 0.1115)}};
  for (const auto& c : cases) {
    SCOPED_TRACE(std::string(sim::toString(c.part)) + " beside " +
                 std::string(sim::toString(c.neighbour)));
    const double yaw = 35.0 * kDeg;
    const Eigen::Vector2d across(-std::sin(yaw), std::cos(yaw));
    const Eigen::Vector2d p = Eigen::Vector2d(0.0, 0.0) + c.across_m * across;
    const std::vector<PlacedPart> parts{
        {c.part, flatPose(0.0, 0.0, TrayScene::kFloorZ, yaw)},
        {c.neighbour, flatPose(p.x(), p.y(), TrayScene::kFloorZ, yaw)}};
    const Outcome out = run(parts, cameraAbove(0.0, 0.0, 0.8), c.part);
    ASSERT_TRUE(out.result.accepted) << out.result.reason;
    const auto e = errorToNearest(parts, c.part, out.result.X_WO);
    EXPECT_LT(e[0], 0.003);
    EXPECT_LT(e[1], rotationTolerance(c.part));
  }
}

TEST_F(SelfInitializerTest, APoseShiftedAcrossAnEdgeFailsTheOutlineDepthCheck) {
  // The check behind self-initialisation's last test: the true pose agrees along every edge, the
  // same pose shifted across the long side disagrees along one of them. A module's 35 mm sides
  // tell 6 mm; a bracket's 4 mm leg top, searched within 3 mm for the tracker's few millimetres
  // of error on it, only 10 mm (its leg's side face lies within the depth tolerance nearer).
  for (const auto cls : {sim::PartClass::kBatteryModule, sim::PartClass::kLBracket}) {
    SCOPED_TRACE(sim::toString(cls));
    const double detected = cls == sim::PartClass::kLBracket ? 0.01 : 0.006;
    const Eigen::Isometry3d X_WO = flatPose(0.05, 0.0, TrayScene::kFloorZ, 0.4);
    const Eigen::Isometry3d X_WC = cameraAbove(0.05, 0.0);
    const test::TrayView view = scene_.render({{cls, X_WO}}, X_WC);
    const EdgeDepthAgreement right =
        tracker_.edgeDepthAgreement(view.frame, cls, X_WC.inverse() * X_WO);
    EXPECT_GE(right.edges, 1);
    EXPECT_GE(right.worst_share, self_init_.config().min_edge_depth_share);
    for (const double shift : {-detected, detected}) {
      SCOPED_TRACE(shift);
      const Eigen::Isometry3d shifted = X_WO * Eigen::Translation3d(0.0, shift, 0.0);
      const EdgeDepthAgreement wrong =
          tracker_.edgeDepthAgreement(view.frame, cls, X_WC.inverse() * shifted);
      EXPECT_LT(wrong.worst_share, self_init_.config().min_edge_depth_share) << wrong.edges;
    }
  }
}

}  // namespace
}  // namespace evb::perception
