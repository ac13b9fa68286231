// The report's bookkeeping of each part: grasp attempts, detections, the request and release
// times, drops and give-ups. Kept apart from the robot's decisions: the robot records what it did
// here; only the report reads it back.
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "sim/types.h"

namespace evb::mission {

/// What the robot did with one part.
struct PartLog {
  int attempts = 0;  // grasp attempts
  int detections = 0;
  bool given_up = false;
  std::string give_up_reason;
  std::string last_failure;  // the robot's failure message of its last failed action ("" if none)
  int last_failure_attempt = 0;  // the grasp attempts made by then (0: it failed before any grasp)
  double first_request_time_s = -1.0;
  double release_time_s = -1.0;
  bool dropped = false;  // lost while carrying
};

/// Names parts for the report. The composition root gives it the identifier, which may read
/// ground truth (the scoring side): which part of the class lies at a detected pose.
class PartLedger {
 public:
  using Identifier = std::function<std::string(sim::PartClass, const Eigen::Isometry3d& X_WO)>;

  explicit PartLedger(Identifier identify = {}) : identify_(std::move(identify)) {}

  /// The bookkeeping name of the part detected at X_WO ("" when none is known).
  std::string nameDetected(sim::PartClass part_class, const Eigen::Isometry3d& X_WO) const {
    return identify_ ? identify_(part_class, X_WO) : std::string();
  }

  /// The log of a part (created empty on first use).
  PartLog& log(const std::string& part_id) { return logs_[part_id]; }
  bool givenUp(const std::string& part_id) const {
    const auto it = logs_.find(part_id);
    return it != logs_.end() && it->second.given_up;
  }
  const std::map<std::string, PartLog>& logs() const { return logs_; }

  /// A part of the class given up while the robot worked on none it had detected (the search
  /// came up empty): its reason waits for the report to put it on one of the class's parts left
  /// without a reason.
  void giveUpUnnamed(sim::PartClass part_class, std::string reason) {
    unnamed_give_ups_[part_class].push_back(std::move(reason));
  }
  const std::map<sim::PartClass, std::vector<std::string>>& unnamedGiveUps() const {
    return unnamed_give_ups_;
  }

 private:
  Identifier identify_;
  std::map<std::string, PartLog> logs_;
  std::map<sim::PartClass, std::vector<std::string>> unnamed_give_ups_;
};

}  // namespace evb::mission
