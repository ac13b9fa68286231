// The operator desk: a request to initialise the tracker on a camera frame, the clicks that
// answer it, the tracked pose and its quality, the person's accept, and the retry after a pose the
// quality gate rejected. The one set of operator types shared by the robot, the run and the API.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/types.h"

namespace evb::perception {
class Tracker;
}

namespace evb::mission {

/// A pending request: click the init points of a class, in order, on one camera frame.
struct OperatorRequest {
  std::uint64_t request_id = 0;
  std::uint64_t frame_number = 0;  // the camera frame the clicks refer to
  sim::PartClass part_class = sim::PartClass::kCoverPlateA;
  std::vector<std::string> point_labels;      // in the order they must be clicked
  std::string picture_path;                   // PNG of the class with its points marked
  std::optional<std::string> last_rejection;  // why the previous answer was rejected
  bool awaiting_acceptance = false;           // the tracked pose waits for Accept or new clicks
  bool proposed = false;  // the pose waiting is the robot's own proposal, not from clicks
};

/// The tracker's answer to a set of clicks.
struct TrackingOutcome {
  bool accepted = false;         // passed the quality gate
  std::string rejection_reason;  // when not accepted
  Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();  // from the robot's camera estimate
  double projection_error_deg = 0.0;  // ViSP's mean angle between model edges and image gradients
  double valid_edge_share = 0.0;
  std::vector<std::uint8_t> overlay_png;  // the frame with the model drawn at the pose (web only)
};

/// Thrown when the desk's state does not allow a call (no request, stale frame, nothing to
/// accept); the server answers 409.
struct OperatorStateError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// How a request ended.
struct DeskVerdict {
  enum class Kind { kAccepted, kDeclined, kGaveUp };
  Kind kind = Kind::kAccepted;
  sim::PartClass part_class = sim::PartClass::kCoverPlateA;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();  // kAccepted
  std::string reason;                                      // kGaveUp
  double request_open_time_s = 0.0;
  bool from_proposal = false;  // kAccepted: the robot's proposal, accepted without clicks
};

/// What the desk needs from the robot.
struct DeskHooks {
  std::function<double()> now;
  /// A new frame for a new request (the robot's camera, now); returns it.
  std::function<const sim::RgbdFrame&()> capture_frame;
  /// The robot's estimate of its camera pose X_WC now.
  std::function<Eigen::Isometry3d()> camera_pose_estimate;
  /// Called once when a request ends.
  std::function<void(const DeskVerdict&)> on_verdict;
};

/// The request / clicks / outcome / accept / retry state machine. Counts requests, rejections
/// and the time a person spent on them. One thread calls it (the run thread).
class OperatorDesk {
 public:
  OperatorDesk(perception::Tracker& tracker, int max_answers, DeskHooks hooks);

  /// Opens a request for the class on `frame` (which the desk keeps referring to; it must stay
  /// alive and unchanged until the next capture), counting the answers anew.
  void open(sim::PartClass part_class, const sim::RgbdFrame& frame);
  /// Opens a request whose pose the robot proposes (it passed the quality gate): a person
  /// accepts it, or clicks the init points to correct it. Counts as a request.
  void propose(sim::PartClass part_class, const sim::RgbdFrame& frame, TrackingOutcome proposal);
  /// Ends any request without a verdict (the tree halted the detection).
  void cancel();

  bool isOpen() const { return state_ != State::kIdle; }
  bool awaitingAcceptance() const { return state_ == State::kAwaitingAcceptance; }
  std::optional<OperatorRequest> request() const;
  const sim::RgbdFrame* frame() const { return frame_; }
  double requestOpenTimeS() const { return request_open_time_s_; }
  /// The pose last tracked or proposed on the open request, with its overlay.
  const std::optional<TrackingOutcome>& lastOutcome() const { return last_outcome_; }

  /// A person's clicks on the request's frame: tracked, shown with an overlay. A rejected pose
  /// leaves the request open for new clicks. Throws OperatorStateError (no request, stale frame)
  /// or std::invalid_argument (unusable clicks: count, NaN, outside the image).
  TrackingOutcome submit(std::uint64_t frame_number, const std::vector<sim::ImagePoint>& points);
  /// The simulated person's answer: counts the time since the request opened, tracks; on a
  /// rejection asks again on a new frame, or gives up after max_answers.
  TrackingOutcome answer(const std::vector<sim::ImagePoint>& points);
  /// The simulated person sees no part of the class: the request ends declined.
  void decline();
  /// Accepts the last tracked pose, which passed the gate. Throws OperatorStateError otherwise.
  void accept();

  int requests() const { return requests_; }
  int rejections() const { return rejections_; }
  double operatorTimeS() const { return operator_time_s_; }

 private:
  enum class State { kIdle, kWaitingForClicks, kAwaitingAcceptance };
  TrackingOutcome track(const std::vector<sim::ImagePoint>& points, bool with_overlay);
  void openOn(sim::PartClass part_class, const sim::RgbdFrame& frame,
              std::optional<std::string> rejection);
  void finish(DeskVerdict verdict);

  perception::Tracker& tracker_;
  int max_answers_;
  DeskHooks hooks_;
  State state_ = State::kIdle;
  OperatorRequest request_;
  const sim::RgbdFrame* frame_ = nullptr;
  std::optional<TrackingOutcome> last_outcome_;
  std::uint64_t request_counter_ = 0;
  double request_open_time_s_ = 0.0;
  int answers_ = 0;
  int requests_ = 0;
  int rejections_ = 0;
  double operator_time_s_ = 0.0;
};

}  // namespace evb::mission
