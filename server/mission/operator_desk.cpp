// The operator desk's state machine.
#include "server/mission/operator_desk.h"

#include "perception/object_model.h"
#include "perception/tracker.h"
#include "server/mission/mission_log.h"

namespace evb::mission {

OperatorDesk::OperatorDesk(perception::Tracker& tracker, int max_answers, DeskHooks hooks)
    : tracker_(tracker), max_answers_(max_answers), hooks_(std::move(hooks)) {}

void OperatorDesk::open(sim::PartClass part_class, const sim::RgbdFrame& frame) {
  last_outcome_.reset();
  answers_ = 0;
  openOn(part_class, frame, std::nullopt);
}

void OperatorDesk::openOn(sim::PartClass part_class, const sim::RgbdFrame& frame,
                          std::optional<std::string> rejection) {
  const perception::ObjectModel& model = tracker_.model(part_class);
  frame_ = &frame;
  request_ = OperatorRequest{};
  request_.request_id = ++request_counter_;
  request_.frame_number = frame.frame_number;
  request_.part_class = part_class;
  for (const perception::InitPoint& point : model.init_points) {
    request_.point_labels.push_back(point.label);
  }
  request_.picture_path = model.picture_path;
  request_.last_rejection = std::move(rejection);
  ++requests_;
  state_ = State::kWaitingForClicks;
  request_open_time_s_ = hooks_.now();
  missionLog()->debug("t={:.1f}s: operator request {} for {} on frame {}", request_open_time_s_,
                      request_.request_id, sim::toString(part_class), request_.frame_number);
}

void OperatorDesk::propose(sim::PartClass part_class, const sim::RgbdFrame& frame,
                           TrackingOutcome proposal) {
  answers_ = 0;
  openOn(part_class, frame, std::nullopt);
  state_ = State::kAwaitingAcceptance;
  request_.awaiting_acceptance = true;
  request_.proposed = true;
  last_outcome_ = std::move(proposal);
}

void OperatorDesk::cancel() {
  state_ = State::kIdle;
  request_ = OperatorRequest{};
}

std::optional<OperatorRequest> OperatorDesk::request() const {
  if (state_ == State::kIdle) return std::nullopt;
  return request_;
}

TrackingOutcome OperatorDesk::submit(std::uint64_t frame_number,
                                     const std::vector<sim::ImagePoint>& points) {
  if (state_ == State::kIdle) throw OperatorStateError("no operator request is pending");
  if (frame_number != request_.frame_number) {
    throw OperatorStateError("frame " + std::to_string(frame_number) +
                             " is stale: the request refers to frame " +
                             std::to_string(request_.frame_number));
  }
  const std::string invalid = tracker_.validateClicks(*frame_, request_.part_class, points);
  if (!invalid.empty()) throw std::invalid_argument(invalid);
  state_ = State::kWaitingForClicks;
  // A person's time on the request counts as operator time.
  const double now = hooks_.now();
  operator_time_s_ += now - request_open_time_s_;
  request_open_time_s_ = now;
  return track(points, /*with_overlay=*/true);
}

TrackingOutcome OperatorDesk::answer(const std::vector<sim::ImagePoint>& points) {
  if (state_ != State::kWaitingForClicks) {
    throw OperatorStateError("no operator request is pending");
  }
  operator_time_s_ += hooks_.now() - request_open_time_s_;
  TrackingOutcome outcome = track(points, /*with_overlay=*/false);
  if (outcome.accepted) return outcome;
  if (answers_ >= max_answers_) {
    DeskVerdict verdict;
    verdict.kind = DeskVerdict::Kind::kGaveUp;
    verdict.part_class = request_.part_class;
    verdict.reason = "not_detected: the operator's " + std::to_string(answers_) +
                     " answers were rejected (last: " + outcome.rejection_reason + ")";
    finish(std::move(verdict));
  } else {
    // Ask again on a new frame: the person looks at the scene anew.
    openOn(request_.part_class, hooks_.capture_frame(), outcome.rejection_reason);
  }
  return outcome;
}

void OperatorDesk::decline() {
  if (state_ != State::kWaitingForClicks) {
    throw OperatorStateError("no operator request is pending");
  }
  operator_time_s_ += hooks_.now() - request_open_time_s_;
  DeskVerdict verdict;
  verdict.kind = DeskVerdict::Kind::kDeclined;
  verdict.part_class = request_.part_class;
  finish(std::move(verdict));
}

void OperatorDesk::accept() {
  if (state_ != State::kAwaitingAcceptance || !last_outcome_) {
    throw OperatorStateError("there is no tracked pose to accept");
  }
  DeskVerdict verdict;
  verdict.kind = DeskVerdict::Kind::kAccepted;
  verdict.part_class = request_.part_class;
  verdict.X_WO = last_outcome_->X_WO;
  verdict.request_open_time_s = request_open_time_s_;
  verdict.from_proposal = request_.proposed;
  finish(std::move(verdict));
}

TrackingOutcome OperatorDesk::track(const std::vector<sim::ImagePoint>& points, bool with_overlay) {
  const perception::TrackResult result = tracker_.track(*frame_, request_.part_class, points);
  TrackingOutcome outcome;
  outcome.accepted = result.accepted();
  outcome.rejection_reason = result.reason;
  outcome.X_CO = result.X_CO;
  outcome.X_WO = perception::objectPoseInWorld(hooks_.camera_pose_estimate(), result.X_CO);
  outcome.projection_error_deg = result.projection_error_deg;
  outcome.valid_edge_share = result.valid_edge_share;
  if (with_overlay) {
    outcome.overlay_png = tracker_.overlayPng(*frame_, request_.part_class, result.X_CO, points);
  }
  ++answers_;
  if (outcome.accepted) {
    state_ = State::kAwaitingAcceptance;
  } else {
    ++rejections_;
    request_.last_rejection = outcome.rejection_reason;
  }
  request_.awaiting_acceptance = outcome.accepted;
  request_.proposed = false;
  last_outcome_ = outcome;
  return outcome;
}

void OperatorDesk::finish(DeskVerdict verdict) {
  state_ = State::kIdle;
  request_ = OperatorRequest{};
  last_outcome_.reset();
  if (hooks_.on_verdict) hooks_.on_verdict(verdict);
}

}  // namespace evb::mission
