// The search for a part and the operator's part in it.
#include "server/mission/detection_driver.h"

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
                                 PartLedger& ledger, int max_operator_answers)
    : io_(io),
      tracker_(tracker),
      kinematics_(kinematics),
      nav_(nav),
      search_(search),
      ledger_(ledger),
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
    const std::string view_point = search_.nearestViewPoint(nav_.estimate());
    search_.exhaust(view_point, part_class);
    ++depth_skips_;
    progress_ = skills::Progress::failed(
        "not_detected: no " + std::string(sim::toString(part_class)) + " in view (near " +
        view_point + "; the depth image shows nothing of its size and height)");
    return;
  }
  desk_.open(part_class, frame);
}

void DetectionDriver::onVerdict(const DeskVerdict& verdict) {
  const std::string class_name(sim::toString(verdict.part_class));
  switch (verdict.kind) {
    case DeskVerdict::Kind::kAccepted: {
      detection_.part_class = verdict.part_class;
      detection_.X_WO = verdict.X_WO;
      detection_.part_id = ledger_.nameDetected(verdict.part_class, verdict.X_WO);
      missionLog()->debug("t={:.1f}s: detected {} near {}", io_.time(), detection_.part_id,
                          search_.nearestViewPoint(nav_.estimate()));
      if (!detection_.part_id.empty()) {
        PartLog& log = ledger_.log(detection_.part_id);
        ++log.detections;
        if (log.first_request_time_s < 0) log.first_request_time_s = verdict.request_open_time_s;
      }
      progress_ = skills::Progress::succeeded();
      return;
    }
    case DeskVerdict::Kind::kDeclined: {
      // The operator sees no part of the class from here: this view point is done for it.
      const std::string view_point = search_.nearestViewPoint(nav_.estimate());
      search_.exhaust(view_point, verdict.part_class);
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
