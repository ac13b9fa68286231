// OperatorDesk: requests, clicks, the quality gate's rejections, retries, verdicts and operator
// time, with the real tracker on a flat synthetic frame from a scripted robot I/O.
#include "server/mission/operator_desk.h"

#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "perception/object_model.h"
#include "perception/tracker.h"
#include "tests/support/fake_robot_io.h"

namespace evb::mission {
namespace {

using sim::PartClass;
using testing::FakeRobotIo;

constexpr PartClass kClass = PartClass::kBatteryModule;

class OperatorDeskTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tracker_ = new perception::Tracker(perception::defaultModelsDir(EVB_SOURCE_ROOT));
  }
  static void TearDownTestSuite() {
    delete tracker_;
    tracker_ = nullptr;
  }

  /// A desk that asks at most `max_answers` answers; the camera is the fake robot's.
  std::unique_ptr<OperatorDesk> makeDesk(int max_answers) {
    DeskHooks hooks;
    hooks.now = [this] { return io_.time(); };
    hooks.capture_frame = [this]() -> const sim::RgbdFrame& { return capture(); };
    hooks.camera_pose_estimate = [] { return Eigen::Isometry3d::Identity(); };
    hooks.on_verdict = [this](const DeskVerdict& verdict) { verdicts_.push_back(verdict); };
    return std::make_unique<OperatorDesk>(*tracker_, max_answers, std::move(hooks));
  }

  const sim::RgbdFrame& capture() {
    io_.captureRgbd(frame_);
    ++frame_.frame_number;
    return frame_;
  }

  /// The class's init points seen by a camera with the part 0.8 m in front of it, face up:
  /// plausible clicks, but the flat image shows no part.
  std::vector<sim::ImagePoint> plausibleClicks(PartClass part_class = kClass) const {
    Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();
    X_CO.linear() = (Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
    X_CO.translation() = Eigen::Vector3d(0.03, -0.02, 0.8);
    std::vector<sim::ImagePoint> clicks;
    for (const perception::InitPoint& point : tracker_->model(part_class).init_points) {
      clicks.push_back(perception::project(frame_.intrinsics, X_CO * point.p_O));
    }
    return clicks;
  }

  static perception::Tracker* tracker_;
  FakeRobotIo io_;
  sim::RgbdFrame frame_;
  std::vector<DeskVerdict> verdicts_;
};
perception::Tracker* OperatorDeskTest::tracker_ = nullptr;

TEST_F(OperatorDeskTest, TheSyntheticFrameIsFlatAndTheClicksAreUsable) {
  // The premise of the other tests: clicks the desk accepts as input on a featureless frame.
  const sim::RgbdFrame& frame = capture();
  ASSERT_EQ(frame.intrinsics.width, 640);
  ASSERT_EQ(frame.intrinsics.height, 480);
  ASSERT_EQ(frame.rgb.size(), 640u * 480u * 3u);
  ASSERT_EQ(frame.depth_m.size(), 640u * 480u);
  EXPECT_EQ(frame.rgb[12345], 128);
  EXPECT_EQ(frame.depth_m[4321], 1.0f);
  EXPECT_EQ(tracker_->validateClicks(frame, kClass, plausibleClicks()), "");
  // The clicks fit the model (they pass the initial-pose check); only the image rejects them.
  const perception::TrackResult result = tracker_->track(frame, kClass, plausibleClicks());
  EXPECT_EQ(result.verdict, perception::Verdict::kRejected);
  EXPECT_LT(result.init_residual_px, 1.0);
  EXPECT_LT(result.valid_edge_share, tracker_->config().gate.min_valid_edge_share);
}

TEST_F(OperatorDeskTest, RequestCarriesTheClassTheLabelsInOrderAndTheFrameNumber) {
  auto desk = makeDesk(3);
  EXPECT_FALSE(desk->isOpen());
  EXPECT_FALSE(desk->request().has_value());
  frame_.frame_number = 41;
  desk->open(kClass, capture());
  ASSERT_TRUE(desk->isOpen());
  const std::optional<OperatorRequest> request = desk->request();
  ASSERT_TRUE(request.has_value());
  EXPECT_EQ(request->part_class, kClass);
  EXPECT_EQ(request->frame_number, 42u);
  EXPECT_NE(request->request_id, 0u);
  const perception::ObjectModel& model = tracker_->model(kClass);
  ASSERT_EQ(request->point_labels.size(), model.init_points.size());
  for (std::size_t i = 0; i < model.init_points.size(); ++i) {
    EXPECT_EQ(request->point_labels[i], model.init_points[i].label) << "point " << i + 1;
  }
  EXPECT_EQ(request->picture_path, model.picture_path);
  EXPECT_FALSE(request->last_rejection.has_value());
  EXPECT_FALSE(request->awaiting_acceptance);
  EXPECT_EQ(desk->frame(), &frame_);
  EXPECT_EQ(desk->requests(), 1);
  EXPECT_TRUE(verdicts_.empty());
}

TEST_F(OperatorDeskTest, EachRequestGetsANewRequestId) {
  auto desk = makeDesk(3);
  desk->open(kClass, capture());
  const std::uint64_t first = desk->request()->request_id;
  desk->cancel();
  desk->open(PartClass::kLBracket, capture());
  EXPECT_NE(desk->request()->request_id, first);
  EXPECT_EQ(desk->request()->part_class, PartClass::kLBracket);
  EXPECT_EQ(desk->requests(), 2);
}

TEST_F(OperatorDeskTest, SubmitWithoutARequestThrowsOperatorStateError) {
  auto desk = makeDesk(3);
  EXPECT_THROW(desk->submit(0, plausibleClicks()), OperatorStateError);
}

TEST_F(OperatorDeskTest, SubmitOnAStaleFrameThrowsOperatorStateError) {
  auto desk = makeDesk(3);
  desk->open(kClass, capture());
  const std::uint64_t frame_number = desk->request()->frame_number;
  EXPECT_THROW(desk->submit(frame_number - 1, plausibleClicks()), OperatorStateError);
  EXPECT_THROW(desk->submit(frame_number + 1, plausibleClicks()), OperatorStateError);
  EXPECT_EQ(desk->rejections(), 0);
  EXPECT_TRUE(desk->isOpen());
}

TEST_F(OperatorDeskTest, SubmitWithTheWrongNumberOfPointsThrowsInvalidArgumentAndChangesNothing) {
  auto desk = makeDesk(3);
  desk->open(kClass, capture());
  const OperatorRequest before = *desk->request();
  io_.advance(4.0);
  std::vector<sim::ImagePoint> clicks = plausibleClicks();
  clicks.pop_back();
  EXPECT_THROW(desk->submit(before.frame_number, clicks), std::invalid_argument);
  clicks = plausibleClicks();
  clicks.push_back({10.0, 10.0});
  EXPECT_THROW(desk->submit(before.frame_number, clicks), std::invalid_argument);
  ASSERT_TRUE(desk->isOpen());
  EXPECT_EQ(desk->request()->request_id, before.request_id);
  EXPECT_EQ(desk->request()->frame_number, before.frame_number);
  EXPECT_FALSE(desk->request()->last_rejection.has_value());
  EXPECT_EQ(desk->rejections(), 0);
  EXPECT_EQ(desk->requests(), 1);
  EXPECT_EQ(desk->operatorTimeS(), 0.0);
  EXPECT_EQ(desk->requestOpenTimeS(), 0.0);
  EXPECT_FALSE(desk->awaitingAcceptance());
}

TEST_F(OperatorDeskTest, SubmitWithAPointOutsideTheImageThrowsInvalidArgumentAndChangesNothing) {
  auto desk = makeDesk(3);
  desk->open(kClass, capture());
  const OperatorRequest before = *desk->request();
  io_.advance(4.0);
  std::vector<sim::ImagePoint> clicks = plausibleClicks();
  clicks[2].u = 640.5;
  EXPECT_THROW(desk->submit(before.frame_number, clicks), std::invalid_argument);
  clicks = plausibleClicks();
  clicks[0].v = -1.0;
  EXPECT_THROW(desk->submit(before.frame_number, clicks), std::invalid_argument);
  ASSERT_TRUE(desk->isOpen());
  EXPECT_EQ(desk->request()->request_id, before.request_id);
  EXPECT_FALSE(desk->request()->last_rejection.has_value());
  EXPECT_EQ(desk->rejections(), 0);
  EXPECT_EQ(desk->operatorTimeS(), 0.0);
  EXPECT_EQ(io_.captureCalls(), 1);
}

TEST_F(OperatorDeskTest, WrongClicksOnAFlatImageAreRejectedAndTheRequestStaysOnItsFrame) {
  auto desk = makeDesk(3);
  desk->open(kClass, capture());
  const OperatorRequest before = *desk->request();
  const TrackingOutcome outcome = desk->submit(before.frame_number, plausibleClicks());
  EXPECT_FALSE(outcome.accepted);
  EXPECT_FALSE(outcome.rejection_reason.empty());
  EXPECT_FALSE(outcome.overlay_png.empty()) << "the web path shows the overlay";
  EXPECT_EQ(desk->rejections(), 1);
  ASSERT_TRUE(desk->isOpen());
  EXPECT_FALSE(desk->awaitingAcceptance());
  const OperatorRequest after = *desk->request();
  EXPECT_EQ(after.request_id, before.request_id);
  EXPECT_EQ(after.frame_number, before.frame_number);
  EXPECT_EQ(after.last_rejection, outcome.rejection_reason);
  EXPECT_FALSE(after.awaiting_acceptance);
  EXPECT_EQ(desk->requests(), 1);
  EXPECT_EQ(io_.captureCalls(), 1) << "the web path asks again on the same frame";
  EXPECT_TRUE(verdicts_.empty());
  // The person may click again on the same frame, as often as they like.
  desk->submit(before.frame_number, plausibleClicks());
  desk->submit(before.frame_number, plausibleClicks());
  desk->submit(before.frame_number, plausibleClicks());
  EXPECT_EQ(desk->rejections(), 4);
  EXPECT_TRUE(desk->isOpen());
  EXPECT_TRUE(verdicts_.empty());
}

TEST_F(OperatorDeskTest, TheTrackerRejectsTheSameClicksTheSameWay) {
  auto desk = makeDesk(3);
  desk->open(kClass, capture());
  const std::uint64_t frame_number = desk->request()->frame_number;
  const TrackingOutcome first = desk->submit(frame_number, plausibleClicks());
  const TrackingOutcome second = desk->submit(frame_number, plausibleClicks());
  EXPECT_FALSE(first.accepted);
  EXPECT_FALSE(second.accepted);
  EXPECT_EQ(first.rejection_reason, second.rejection_reason);
}

TEST_F(OperatorDeskTest, AnswerWithRejectedClicksReopensOnANewFrame) {
  auto desk = makeDesk(3);
  desk->open(kClass, capture());
  const OperatorRequest before = *desk->request();
  const TrackingOutcome outcome = desk->answer(plausibleClicks());
  EXPECT_FALSE(outcome.accepted);
  EXPECT_TRUE(outcome.overlay_png.empty()) << "the simulated person needs no overlay";
  ASSERT_TRUE(desk->isOpen());
  const OperatorRequest after = *desk->request();
  EXPECT_NE(after.request_id, before.request_id);
  EXPECT_NE(after.frame_number, before.frame_number);
  EXPECT_EQ(after.frame_number, frame_.frame_number);
  EXPECT_EQ(after.part_class, kClass);
  EXPECT_EQ(after.last_rejection, outcome.rejection_reason);
  EXPECT_EQ(after.point_labels, before.point_labels);
  EXPECT_EQ(io_.captureCalls(), 2);
  EXPECT_EQ(desk->requests(), 2);
  EXPECT_EQ(desk->rejections(), 1);
  EXPECT_TRUE(verdicts_.empty());
  // The stale frame is refused now.
  EXPECT_THROW(desk->submit(before.frame_number, plausibleClicks()), OperatorStateError);
}

TEST_F(OperatorDeskTest, AfterMaxAnswersRejectedTheDeskGivesUpNamingTheCount) {
  auto desk = makeDesk(2);
  desk->open(kClass, capture());
  desk->answer(plausibleClicks());
  ASSERT_TRUE(desk->isOpen());
  EXPECT_TRUE(verdicts_.empty());
  const TrackingOutcome last = desk->answer(plausibleClicks());
  EXPECT_FALSE(last.accepted);
  EXPECT_FALSE(desk->isOpen());
  EXPECT_FALSE(desk->request().has_value());
  ASSERT_EQ(verdicts_.size(), 1u);
  EXPECT_EQ(verdicts_[0].kind, DeskVerdict::Kind::kGaveUp);
  EXPECT_EQ(verdicts_[0].part_class, kClass);
  EXPECT_NE(verdicts_[0].reason.find("2 answers"), std::string::npos) << verdicts_[0].reason;
  EXPECT_NE(verdicts_[0].reason.find(last.rejection_reason), std::string::npos);
  EXPECT_EQ(desk->rejections(), 2);
  EXPECT_EQ(desk->requests(), 2);
  EXPECT_EQ(io_.captureCalls(), 2) << "no new frame after the last answer";
  EXPECT_THROW(desk->answer(plausibleClicks()), OperatorStateError);
}

TEST_F(OperatorDeskTest, OpenCountsTheAnswersAnew) {
  auto desk = makeDesk(2);
  desk->open(kClass, capture());
  desk->answer(plausibleClicks());  // one of two answers used
  desk->cancel();
  desk->open(kClass, capture());
  desk->answer(plausibleClicks());
  EXPECT_TRUE(desk->isOpen()) << "the new request has its own two answers";
  EXPECT_TRUE(verdicts_.empty());
  desk->answer(plausibleClicks());
  EXPECT_FALSE(desk->isOpen());
  ASSERT_EQ(verdicts_.size(), 1u);
  EXPECT_EQ(verdicts_[0].kind, DeskVerdict::Kind::kGaveUp);
}

TEST_F(OperatorDeskTest, DeclineEndsTheRequestDeclined) {
  auto desk = makeDesk(3);
  desk->open(PartClass::kCoverPlateB, capture());
  desk->decline();
  EXPECT_FALSE(desk->isOpen());
  EXPECT_FALSE(desk->request().has_value());
  ASSERT_EQ(verdicts_.size(), 1u);
  EXPECT_EQ(verdicts_[0].kind, DeskVerdict::Kind::kDeclined);
  EXPECT_EQ(verdicts_[0].part_class, PartClass::kCoverPlateB);
  EXPECT_THROW(desk->decline(), OperatorStateError);
  EXPECT_EQ(verdicts_.size(), 1u);
}

TEST_F(OperatorDeskTest, AcceptWithNothingTrackedThrowsOperatorStateError) {
  auto desk = makeDesk(3);
  EXPECT_THROW(desk->accept(), OperatorStateError);
  desk->open(kClass, capture());
  EXPECT_THROW(desk->accept(), OperatorStateError);
  // A rejected pose is not there to accept either.
  desk->submit(desk->request()->frame_number, plausibleClicks());
  EXPECT_THROW(desk->accept(), OperatorStateError);
  EXPECT_TRUE(desk->isOpen());
  EXPECT_TRUE(verdicts_.empty());
}

TEST_F(OperatorDeskTest, CancelLeavesNoRequestAndNoVerdict) {
  auto desk = makeDesk(3);
  desk->open(kClass, capture());
  const std::uint64_t frame_number = desk->request()->frame_number;
  desk->cancel();
  EXPECT_FALSE(desk->isOpen());
  EXPECT_FALSE(desk->awaitingAcceptance());
  EXPECT_FALSE(desk->request().has_value());
  EXPECT_TRUE(verdicts_.empty());
  EXPECT_THROW(desk->submit(frame_number, plausibleClicks()), OperatorStateError);
  EXPECT_THROW(desk->answer(plausibleClicks()), OperatorStateError);
  EXPECT_THROW(desk->decline(), OperatorStateError);
}

TEST_F(OperatorDeskTest, OperatorTimeCountsTheClockBetweenOpenAndAnswer) {
  auto desk = makeDesk(3);
  io_.setTime(5.0);
  desk->open(kClass, capture());
  EXPECT_EQ(desk->requestOpenTimeS(), 5.0);
  io_.advance(2.5);
  desk->answer(plausibleClicks());  // rejected: reopened at 7.5 s
  EXPECT_DOUBLE_EQ(desk->operatorTimeS(), 2.5);
  EXPECT_EQ(desk->requestOpenTimeS(), 7.5);
  io_.advance(1.0);
  desk->decline();
  EXPECT_DOUBLE_EQ(desk->operatorTimeS(), 3.5);
}

TEST_F(OperatorDeskTest, OperatorTimeOnTheWebPathCountsEachStretchOnce) {
  auto desk = makeDesk(3);
  io_.setTime(10.0);
  desk->open(kClass, capture());
  const std::uint64_t frame_number = desk->request()->frame_number;
  io_.advance(2.0);
  desk->submit(frame_number, plausibleClicks());
  EXPECT_DOUBLE_EQ(desk->operatorTimeS(), 2.0);
  io_.advance(3.0);
  desk->submit(frame_number, plausibleClicks());
  EXPECT_DOUBLE_EQ(desk->operatorTimeS(), 5.0);
  desk->cancel();
  io_.advance(100.0);  // no request open: not operator time
  desk->open(kClass, capture());
  io_.advance(1.0);
  desk->decline();
  EXPECT_DOUBLE_EQ(desk->operatorTimeS(), 6.0);
}

}  // namespace
}  // namespace evb::mission
