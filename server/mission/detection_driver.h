// DetectObject's work: look at the tray with the depth camera, ask the operator desk to
// initialise the tracker on a part of the class when the tray map shows a candidate, and turn the
// accepted pose into a detection; or re-track a known part from the current pose.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>

#include "bt/skills/robot.h"
#include "server/mission/operator_desk.h"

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
                  int max_operator_answers);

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

 private:
  const sim::RgbdFrame& capture();
  Eigen::Isometry3d cameraPoseEstimate() const;
  void search(sim::PartClass part_class);
  void refine(const skills::Detection& prior);
  void onVerdict(const DeskVerdict& verdict);

  RobotIo& io_;
  perception::Tracker& tracker_;
  const planning::Kinematics& kinematics_;
  const NavigationDriver& nav_;
  PartSearch& search_;
  PartLedger& ledger_;
  OperatorDesk desk_;
  sim::RgbdFrame frame_;
  std::uint64_t frame_number_ = 0;
  skills::Progress progress_;
  skills::Detection detection_;
  int depth_skips_ = 0;
};

}  // namespace evb::mission
