// The robot's behaviour-tree nodes (the paper's six actions and one condition, plus GiveUpPart)
// and their registration in a bt::Factory.
#pragma once

#include <string>
#include <string_view>

#include "bt/convert.h"
#include "bt/factory.h"
#include "bt/skills/robot.h"

namespace evb::bt {

/// A base pose as "x;y;yaw" (m, m, rad) in XML attributes and on the blackboard.
template <>
struct Convert<sim::Pose2> {
  static constexpr bool kAvailable = true;
  static sim::Pose2 fromString(std::string_view text);
  static std::string toString(const sim::Pose2& pose);
};

}  // namespace evb::bt

namespace evb::skills {

/// Registers NavigateTo, ComputePose, LookAtTable, DetectObject, IsObjectReachable, Grasp, Place
/// and GiveUpPart acting on `robot`. With robot == nullptr the nodes are registered for their
/// models only (validation, `evbsort tree models`); ticking one then fails with a reason.
void registerSkills(bt::Factory& factory, Robot* robot);

/// The blackboard key where a failing skill writes why it failed.
inline constexpr std::string_view kFailureReasonKey = "failure_reason";

}  // namespace evb::skills
