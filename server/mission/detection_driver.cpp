// The search for a part and the operator's part in it.
#include "server/mission/detection_driver.h"

#include <algorithm>
#include <cmath>

#include "perception/object_model.h"
#include "perception/tracker.h"
#include "planning/arm_types.h"
#include "planning/kinematics.h"
#include "server/mission/mission_log.h"
#include "server/mission/navigation_driver.h"
#include "server/mission/part_ledger.h"
#include "server/mission/part_search.h"
#include "server/mission/robot_io.h"

namespace evb::mission {

DetectionDriver::DetectionDriver(RobotIo& io, perception::Tracker& tracker,
                                 const planning::Kinematics& kinematics,
                                 const NavigationDriver& nav, PartSearch& search,
                                 PartLedger& ledger, int max_operator_answers, OperatorMode mode)
    : io_(io),
      tracker_(tracker),
      kinematics_(kinematics),
      nav_(nav),
      search_(search),
      ledger_(ledger),
      mode_(mode),
      self_init_(tracker),
      desk_(tracker, max_operator_answers,
            DeskHooks{[this] { return io_.time(); },
                      [this]() -> const sim::RgbdFrame& { return capture(); },
                      [this] { return cameraPoseEstimate(); },
                      [this](const DeskVerdict& verdict) { onVerdict(verdict); }}) {}

const sim::RgbdFrame& DetectionDriver::capture() {
  io_.captureRgbd(frame_);
  frame_.frame_number = ++frame_number_;
  return frame_;
}

Eigen::Isometry3d DetectionDriver::cameraPoseEstimate() const {
  return planning::toIsometry(nav_.estimate()) * kinematics_.cameraPose(io_.armJointPositions());
}

void DetectionDriver::start(sim::PartClass part_class,
                            const std::optional<skills::Detection>& prior) {
  progress_ = skills::Progress::running();
  if (prior) {
    refine(*prior);
    return;
  }
  search(part_class);
}

void DetectionDriver::cancel() {
  desk_.cancel();
  progress_ = skills::Progress{};
}

// A new search at a view point: the frame goes into the tray map first, and the operator is
// asked only when the map shows something in view that may be a part of the class.
void DetectionDriver::search(sim::PartClass part_class) {
  const sim::RgbdFrame& frame = capture();
  const Eigen::Isometry3d X_WC = cameraPoseEstimate();
  search_.integrate(frame, X_WC);
  if (search_.trustsTrayMap(part_class) && !search_.mayBeInView(part_class, X_WC)) {
    const std::string view_point = search_.searchedInVain(nav_.estimate(), part_class);
    ++depth_skips_;
    progress_ = skills::Progress::failed(
        "not_detected: no " + std::string(sim::toString(part_class)) + " in view (near " +
        view_point + "; the depth image shows nothing of its size and height)");
    return;
  }
  if (robotSelfInitialises(mode_)) {
    const perception::SelfInitResult result = self_init_.initialise(
        frame, X_WC, search_.trayMap(), part_class, search_.setAside(part_class));
    ++self_init_attempts_;
    self_init_ms_ += result.elapsed_ms;
    if (result.accepted) {
      if (mode_ == OperatorMode::kAssist) {
        // A person confirms what the robot found: one click when it is right.
        TrackingOutcome proposal;
        proposal.accepted = true;
        proposal.X_CO = result.track.X_CO;
        proposal.X_WO = result.X_WO;
        proposal.projection_error_deg = result.track.projection_error_deg;
        proposal.valid_edge_share = result.track.valid_edge_share;
        proposal.overlay_png = tracker_.overlayPng(frame, part_class, result.track.X_CO);
        desk_.propose(part_class, frame, std::move(proposal));
        return;
      }
      ++self_initialisations_;
      missionLog()->debug("t={:.1f}s: self-initialised a {} ({} hypotheses, {} tracked, {:.1f} ms)",
                          io_.time(), sim::toString(part_class), result.hypotheses, result.tracked,
                          result.elapsed_ms);
      detected(part_class, result.X_WO, io_.time());
      return;
    }
    const std::string view_point = search_.nearestViewPoint(nav_.estimate());
    missionLog()->debug("t={:.1f}s: self-initialisation near {}: {}", io_.time(), view_point,
                        result.reason);
    search_.cutByEdge(part_class, result.cut_by_edge);
    // A part cut by the image's edge, or nothing of its size in view, is for another view point
    // to show; a person is asked only about a part the robot sees whole but cannot resolve, or
    // once every view point was searched in vain.
    const bool person_may_help = result.tracked > 0 || !search_.trustsTrayMap(part_class);
    if (mode_ == OperatorMode::kNone || !person_may_help) {
      search_.searchedInVain(nav_.estimate(), part_class);
      progress_ =
          skills::Progress::failed("not_detected: " + result.reason + " (near " + view_point + ")");
      return;
    }
    ++operator_fallbacks_;
  }
  desk_.open(part_class, frame);
}

void DetectionDriver::detected(sim::PartClass part_class, const Eigen::Isometry3d& X_WO,
                               double request_time_s) {
  detection_.part_class = part_class;
  detection_.X_WO = X_WO;
  detection_.part_id = ledger_.nameDetected(part_class, X_WO);
  if (missionLog()->should_log(spdlog::level::debug)) {
    const Eigen::Vector3d p = X_WO.translation();
    const Eigen::Vector3d x = X_WO.linear().col(0);
    const double tilt_deg = std::acos(std::clamp(X_WO.linear()(2, 2), -1.0, 1.0)) * 180.0 / M_PI;
    missionLog()->debug(
        "t={:.1f}s: detected {} near {} at ({:.4f}, {:.4f}, {:.4f}), yaw {:.2f} deg, tilt {:.2f} "
        "deg",
        io_.time(), detection_.part_id, search_.nearestViewPoint(nav_.estimate()), p.x(), p.y(),
        p.z(), std::atan2(x.y(), x.x()) * 180.0 / M_PI, tilt_deg);
  }
  if (!detection_.part_id.empty()) {
    PartLog& log = ledger_.log(detection_.part_id);
    ++log.detections;
    if (log.first_request_time_s < 0) log.first_request_time_s = request_time_s;
  }
  progress_ = skills::Progress::succeeded();
}

void DetectionDriver::onVerdict(const DeskVerdict& verdict) {
  const std::string class_name(sim::toString(verdict.part_class));
  switch (verdict.kind) {
    case DeskVerdict::Kind::kAccepted: {
      // A proposal accepted as it was is the robot's own initialisation; after clicks it is
      // the person's.
      if (verdict.from_proposal) ++self_initialisations_;
      detected(verdict.part_class, verdict.X_WO, verdict.request_open_time_s);
      return;
    }
    case DeskVerdict::Kind::kDeclined: {
      // The operator sees no part of the class from here: this view point is done for it.
      const std::string view_point = search_.searchedInVain(nav_.estimate(), verdict.part_class);
      progress_ = skills::Progress::failed("not_detected: no " + class_name + " in view (near " +
                                           view_point + ")");
      return;
    }
    case DeskVerdict::Kind::kGaveUp:
      progress_ = skills::Progress::failed(verdict.reason);
      return;
  }
}

// Re-tracks a known part from the current camera pose: the prior, seen from here, gives the
// initialisation the operator's clicks would give.
void DetectionDriver::refine(const skills::Detection& prior) {
  const sim::RgbdFrame& frame = capture();
  const Eigen::Isometry3d X_CO_predicted = cameraPoseEstimate().inverse() * prior.X_WO;
  const perception::ObjectModel& model = tracker_.model(prior.part_class);
  std::vector<sim::ImagePoint> points;
  for (const perception::InitPoint& point : model.init_points) {
    points.push_back(perception::project(frame.intrinsics, X_CO_predicted * point.p_O));
  }
  detection_ = prior;
  if (tracker_.validateClicks(frame, prior.part_class, points).empty()) {
    const perception::TrackResult result = tracker_.track(frame, prior.part_class, points);
    if (result.accepted()) {
      detection_.X_WO = perception::objectPoseInWorld(cameraPoseEstimate(), result.X_CO);
    } else {
      missionLog()->info("t={:.1f}s: refining {} failed ({}); keeping the prior estimate",
                         io_.time(), prior.part_id, result.reason);
    }
  }
  desk_.cancel();
  progress_ = skills::Progress::succeeded();
}

}  // namespace evb::mission
