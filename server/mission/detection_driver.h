// DetectObject's work: look at the tray with the depth camera and, when the tray map shows a
// candidate of the class, initialise the tracker on it: by itself from the tray map, or through
// the operator desk (a person's clicks, or a person confirming the robot's proposal), as the
// operator mode says; turn the accepted pose into a detection. Or re-track a known part from the
// current pose.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>

#include "bt/skills/robot.h"
#include "perception/self_initializer.h"
#include "server/mission/operator_desk.h"
#include "server/mission/operator_mode.h"

namespace evb::perception {
class Tracker;
}
namespace evb::planning {
class Kinematics;
}

namespace evb::mission {

class RobotIo;
class NavigationDriver;
class PartSearch;
class PartLedger;

class DetectionDriver {
 public:
  DetectionDriver(RobotIo& io, perception::Tracker& tracker, const planning::Kinematics& kinematics,
                  const NavigationDriver& nav, PartSearch& search, PartLedger& ledger,
                  int max_operator_answers, OperatorMode mode);

  /// Starts a search for a part of the class at the current view point, or (with a prior)
  /// re-tracks that part from here without the operator.
  void start(sim::PartClass part_class, const std::optional<skills::Detection>& prior);
  skills::Progress progress() const { return progress_; }
  const skills::Detection& detection() const { return detection_; }
  void cancel();

  OperatorDesk& desk() { return desk_; }
  const OperatorDesk& desk() const { return desk_; }
  /// The last camera frame taken (for the operator page), null before the first.
  const sim::RgbdFrame* lastFrame() const { return frame_number_ > 0 ? &frame_ : nullptr; }
  /// Searches ended without asking the operator (the depth image showed nothing of the class).
  int searchesEndedByDepth() const { return depth_skips_; }
  /// Detections the robot initialised by itself (in assist mode: proposals a person accepted).
  int selfInitialisations() const { return self_initialisations_; }
  /// Searches where self-initialisation found nothing and a person was asked instead.
  int operatorFallbacks() const { return operator_fallbacks_; }
  /// Self-initialisation requests, and the wall time they took (ms), for the report.
  int selfInitAttempts() const { return self_init_attempts_; }
  double selfInitMs() const { return self_init_ms_; }
  OperatorMode mode() const { return mode_; }

 private:
  const sim::RgbdFrame& capture();
  Eigen::Isometry3d cameraPoseEstimate() const;
  void search(sim::PartClass part_class);
  void refine(const skills::Detection& prior);
  void onVerdict(const DeskVerdict& verdict);
  void detected(sim::PartClass part_class, const Eigen::Isometry3d& X_WO, double request_time_s);

  RobotIo& io_;
  perception::Tracker& tracker_;
  const planning::Kinematics& kinematics_;
  const NavigationDriver& nav_;
  PartSearch& search_;
  PartLedger& ledger_;
  OperatorMode mode_;
  perception::SelfInitializer self_init_;
  OperatorDesk desk_;
  sim::RgbdFrame frame_;
  std::uint64_t frame_number_ = 0;
  skills::Progress progress_;
  skills::Detection detection_;
  int depth_skips_ = 0;
  int self_initialisations_ = 0;
  int operator_fallbacks_ = 0;
  int self_init_attempts_ = 0;
  double self_init_ms_ = 0.0;
};

}  // namespace evb::mission
