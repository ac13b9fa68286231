// Tracker on rendered tray views (sim's Embree camera): accurate poses from good clicks, rejection
// of bad initialisations, clear errors for malformed clicks, the overlay and the map-frame pose.
#include "perception/tracker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "perception/simulated_operator.h"
#include "tests/perception/tray_scene.h"

namespace evb::perception {
namespace {

using sim::PartClass;

constexpr double kDeg = M_PI / 180.0;

class TrackerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tracker_ = new Tracker(defaultModelsDir(EVB_SOURCE_ROOT));
    scene_ = new test::TrayScene(5, EVB_SOURCE_ROOT);
  }
  static void TearDownTestSuite() {
    delete tracker_;
    delete scene_;
  }
  static Tracker* tracker_;
  static test::TrayScene* scene_;
};
Tracker* TrackerTest::tracker_ = nullptr;
test::TrayScene* TrackerTest::scene_ = nullptr;

TEST_F(TrackerTest, GoodClicksGiveAPoseWithinTwoMillimetresAndHalfADegree) {
  std::mt19937_64 rng(21);
  SimulatedOperator op(7);
  for (const auto cls : sim::kAllPartClasses) {
    const auto& model = tracker_->model(cls);
    for (int i = 0; i < 2; ++i) {
      const auto view = scene_->randomView(model, rng);
      const auto answer = op.click(model, view.X_CO_true, view.frame.intrinsics);
      const TrackResult r = tracker_->track(view.frame, cls, answer.points);
      const auto err = poseError(model, r.X_CO, view.X_CO_true);
      SCOPED_TRACE(std::string(sim::toString(cls)) + " view " + std::to_string(i) + ": " +
                   r.reason);
      EXPECT_TRUE(r.accepted());
      EXPECT_LT(err[0], 0.002);
      // The bracket is small in the image (115 px long at 0.8 m): its tilt is the least certain.
      EXPECT_LT(err[1], (cls == PartClass::kLBracket ? 1.0 : 0.5) * kDeg);
      EXPECT_GT(r.valid_edge_share, tracker_->config().gate.min_valid_edge_share);
      EXPECT_GT(r.depth_inlier_share, 0.9);
      EXPECT_LT(r.click_residual_px, 8.0);
    }
  }
}

TEST_F(TrackerTest, WrongOrderWrongPartAndFarClicksAreRejected) {
  std::mt19937_64 rng(33);
  SimulatedOperator op(9);
  for (const auto cls : sim::kAllPartClasses) {
    const auto& model = tracker_->model(cls);
    for (const auto fault :
         {OperatorFault::kWrongOrder, OperatorFault::kWrongPart, OperatorFault::kFarFromCorners}) {
      for (int i = 0; i < 2; ++i) {
        const auto view = scene_->randomView(model, rng);
        std::vector<DecoyPart> decoys;
        for (const auto& other : view.others) {
          decoys.push_back({&tracker_->model(other.part_class), view.X_WC.inverse() * other.X_WO});
        }
        const auto answer = op.clickWithFault(model, view.X_CO_true, view.frame.intrinsics, fault);
        const TrackResult r = tracker_->track(view.frame, cls, answer.points);
        SCOPED_TRACE(std::string(sim::toString(cls)) + " " + std::string(toString(fault)));
        EXPECT_FALSE(r.accepted());
        EXPECT_FALSE(r.reason.empty());
      }
    }
  }
}

TEST_F(TrackerTest, ClicksOnAPartOfAnotherClassBesideItAreRejected) {
  // A battery module (0.303 x 0.223) looks like a cover plate B (0.35 x 0.25) from above: only
  // depth tells that a plate fitted to its top would float or sink.
  const std::vector<std::pair<PartClass, PartClass>> pairs = {
      {PartClass::kCoverPlateB, PartClass::kBatteryModule},
      {PartClass::kBatteryModule, PartClass::kCoverPlateB},
      {PartClass::kCoverPlateA, PartClass::kBatteryModule},
      {PartClass::kLBracket, PartClass::kCoverPlateB}};
  SimulatedOperator op(3);
  for (const auto& [wanted, clicked] : pairs) {
    const test::PlacedPart decoy{clicked, test::flatPose(0.05, 0.02, 0.55, 0.2)};
    const test::PlacedPart target{wanted, test::flatPose(0.05, 0.45, 0.55, 0.0)};
    const auto X_WC = test::lookAt({0.1, -0.35, 1.3}, {0.05, 0.1, 0.55});
    const auto view = scene_->render({target, decoy}, X_WC);
    const std::vector<DecoyPart> decoys = {
        {&tracker_->model(clicked), X_WC.inverse() * decoy.X_WO}};
    const auto answer = op.clickWithFault(tracker_->model(wanted), view.X_CO_true,
                                          view.frame.intrinsics, OperatorFault::kWrongPart, decoys);
    const TrackResult r = tracker_->track(view.frame, wanted, answer.points);
    SCOPED_TRACE(std::string(sim::toString(wanted)) + " clicked on " +
                 std::string(sim::toString(clicked)) + ": " + r.reason);
    EXPECT_EQ(r.verdict, Verdict::kRejected);
  }
}

TEST_F(TrackerTest, AVerdictDependsOnlyOnItsFrameAndClicks) {
  // Whatever the tracker did before (tracks that failed midway over bare tray, an accepted track
  // of another view, an overlay), the same frame and clicks give the same pose to the bit as a
  // new tracker's.
  Tracker used(defaultModelsDir(EVB_SOURCE_ROOT));
  std::mt19937_64 rng(5);
  SimulatedOperator op(7);
  int failed_midway = 0;
  for (int round = 0; round < 2; ++round) {
    for (const PartClass cls : sim::kAllPartClasses) {
      const auto& model = used.model(cls);
      const auto view = scene_->randomView(model, rng);
      const auto good = op.click(model, view.X_CO_true, view.frame.intrinsics);
      Tracker fresh(defaultModelsDir(EVB_SOURCE_ROOT));
      const TrackResult expected = fresh.track(view.frame, cls, good.points);
      for (const double shift_m : {0.06, 0.1}) {
        Eigen::Isometry3d X_WO_bare = view.X_WC * view.X_CO_true;
        X_WO_bare.translation().x() += shift_m;
        const auto bare = op.click(model, view.X_WC.inverse() * X_WO_bare, view.frame.intrinsics);
        const TrackResult miss = used.track(view.frame, cls, bare.points);
        failed_midway += miss.reason.find("tracking failed") != std::string::npos ? 1 : 0;
      }
      used.overlayRgb(view.frame, cls, view.X_CO_true, good.points);
      const TrackResult again = used.track(view.frame, cls, good.points);
      SCOPED_TRACE(std::string(sim::toString(cls)) + " round " + std::to_string(round));
      EXPECT_EQ(again.verdict, expected.verdict) << again.reason << " / " << expected.reason;
      EXPECT_TRUE(again.X_CO.isApprox(expected.X_CO, 0.0))
          << (again.X_CO.translation() - expected.X_CO.translation()).norm() << " m apart";
    }
  }
  EXPECT_GT(failed_midway, 0) << "no miss made ViSP give up midway: the test shows less";
}

TEST_F(TrackerTest, ABracketWithItsLegFacingTheCameraIsTrackedFromEveryClickOfAPerson) {
  // Seen from the leg's side, the leg's top edges lie a few pixels apart and their moving edges
  // find each other's gradients: ViSP's own first-pass cut (40 % of the sites valid) gave up on
  // such views from clicks a person makes, before the gate could judge them.
  Tracker tracker(defaultModelsDir(EVB_SOURCE_ROOT));
  const auto& model = tracker.model(PartClass::kLBracket);
  const test::PlacedPart part{PartClass::kLBracket, test::flatPose(0.05, 0.30, 0.55, 0.0)};
  const auto view = scene_->render({part}, test::lookAt({0.05, -0.05, 1.3}, {0.05, 0.15, 0.55}));
  for (std::uint64_t person = 1; person <= 12; ++person) {
    SimulatedOperator op(person);
    const auto clicks = op.click(model, view.X_CO_true, view.frame.intrinsics);
    const TrackResult r = tracker.track(view.frame, PartClass::kLBracket, clicks.points);
    SCOPED_TRACE("person " + std::to_string(person) + ": " + r.reason);
    EXPECT_TRUE(r.accepted());
    EXPECT_LT(poseError(model, r.X_CO, view.X_CO_true)[0], 0.002);
  }
}

TEST_F(TrackerTest, MalformedClicksGiveAClearErrorNotACrash) {
  std::mt19937_64 rng(4);
  const auto& model = tracker_->model(PartClass::kBatteryModule);
  const auto view = scene_->randomView(model, rng);
  SimulatedOperator op(1);
  const auto good = op.click(model, view.X_CO_true, view.frame.intrinsics).points;
  const auto expectInvalid = [&](std::vector<ImagePoint> clicks, const std::string& words) {
    const TrackResult r = tracker_->track(view.frame, PartClass::kBatteryModule, clicks);
    EXPECT_EQ(r.verdict, Verdict::kInvalidInput) << words;
    EXPECT_NE(r.reason.find(words), std::string::npos) << r.reason;
  };
  expectInvalid({}, "expected 6 points for battery_module, got 0");
  expectInvalid({good.begin(), good.begin() + 3}, "got 3");
  auto outside = good;
  outside[2].u = 700.0;
  expectInvalid(outside, "point 3 (700");
  auto negative = good;
  negative[0].v = -1.0;
  expectInvalid(negative, "outside");
  auto nan = good;
  nan[4].u = std::nan("");
  expectInvalid(nan, "point 5 is not a finite number");
  auto duplicate = good;
  duplicate[3] = duplicate[1];
  expectInvalid(duplicate, "point 4 duplicates point 2");
  sim::RgbdFrame empty;
  const TrackResult r = tracker_->track(empty, PartClass::kBatteryModule, good);
  EXPECT_EQ(r.verdict, Verdict::kInvalidInput);
  EXPECT_NE(r.reason.find("no RGB image"), std::string::npos);
  // The same clicks are fine once repaired: the tracker is not left in a bad state.
  const TrackResult repaired = tracker_->track(view.frame, PartClass::kBatteryModule, good);
  EXPECT_TRUE(repaired.accepted()) << repaired.reason;
}

TEST_F(TrackerTest, TrackersOfTwoRunsAtOnceLeaveStdCoutAsItWas) {
  // Every request builds a ViSP tracker, whose model loading is silenced by swapping std::cout's
  // buffer: two runs doing it at once must not leave std::cout on one of their silenced buffers.
  std::mt19937_64 rng(8);
  const auto view = scene_->randomView(tracker_->model(PartClass::kCoverPlateB), rng);
  std::streambuf* const original = std::cout.rdbuf();
  const auto overlays = [&] {
    Tracker own(defaultModelsDir(EVB_SOURCE_ROOT));
    for (int i = 0; i < 40; ++i)
      own.overlayRgb(view.frame, PartClass::kCoverPlateB, view.X_CO_true);
  };
  std::thread other(overlays);
  overlays();
  other.join();
  EXPECT_EQ(std::cout.rdbuf(), original);
}

TEST_F(TrackerTest, OverlayDrawsTheModelEdgesAtThePose) {
  std::mt19937_64 rng(8);
  const auto& model = tracker_->model(PartClass::kCoverPlateB);
  const auto view = scene_->randomView(model, rng);
  const auto& K = view.frame.intrinsics;
  const auto rgb = tracker_->overlayRgb(view.frame, PartClass::kCoverPlateB, view.X_CO_true);
  ASSERT_EQ(rgb.size(), view.frame.rgb.size());
  // The midpoint of the top face's first edge is drawn green; a far image corner is untouched.
  const Eigen::Vector3d mid = 0.5 * (model.faces[0].vertices[0] + model.faces[0].vertices[1]);
  const ImagePoint q = project(K, view.X_CO_true * mid);
  // The line is anti-aliased: look for its green core within 2 px of the projected edge.
  bool green = false;
  for (int dv = -2; dv <= 2; ++dv) {
    for (int du = -2; du <= 2; ++du) {
      const std::size_t i = 3 * (static_cast<std::size_t>(std::lround(q.v) + dv) * K.width +
                                 static_cast<std::size_t>(std::lround(q.u) + du));
      green = green || (rgb[i + 1] > 220 && rgb[i] < 100 && rgb[i + 2] < 100);
    }
  }
  EXPECT_TRUE(green);
  EXPECT_EQ(rgb[0], view.frame.rgb[0]);
  const auto png = tracker_->overlayPng(view.frame, PartClass::kCoverPlateB, view.X_CO_true);
  const cv::Mat decoded = cv::imdecode(png, cv::IMREAD_COLOR);
  EXPECT_EQ(decoded.cols, K.width);
  EXPECT_EQ(decoded.rows, K.height);
}

TEST(ObjectPoseInWorldTest, ComposesTheCameraEstimateWithTheTrackedPose) {
  const Eigen::Isometry3d X_WC = test::lookAt({0.3, -0.6, 1.2}, {0.1, 0.0, 0.55}, 0.2);
  const Eigen::Isometry3d X_WO = test::flatPose(0.1, 0.05, 0.55, 0.7);
  const Eigen::Isometry3d X_CO = X_WC.inverse() * X_WO;
  EXPECT_TRUE(objectPoseInWorld(X_WC, X_CO).isApprox(X_WO, 1e-12));
  // A camera estimate 1 cm off along x moves the object by the same 1 cm.
  const Eigen::Isometry3d X_WC_off = Eigen::Translation3d(0.01, 0, 0) * X_WC;
  EXPECT_NEAR((objectPoseInWorld(X_WC_off, X_CO).translation() - X_WO.translation()).norm(), 0.01,
              1e-12);
}

}  // namespace
}  // namespace evb::perception
