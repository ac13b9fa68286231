// Node statuses of the behaviour-tree engine (the five of BehaviorTree.CPP v4).
#pragma once

#include <cstdint>
#include <string_view>

namespace evb::bt {

/// The answer of a node to a tick. SKIPPED means "not executed"; a skipped node stays IDLE.
enum class NodeStatus : std::uint8_t { kIdle = 0, kRunning, kSuccess, kFailure, kSkipped };

/// "IDLE", "RUNNING", "SUCCESS", "FAILURE", "SKIPPED" (the spelling of BehaviorTree.CPP).
std::string_view toString(NodeStatus status);

/// SUCCESS or FAILURE.
constexpr bool isCompleted(NodeStatus status) {
  return status == NodeStatus::kSuccess || status == NodeStatus::kFailure;
}

/// RUNNING, SUCCESS or FAILURE (neither IDLE nor SKIPPED).
constexpr bool isActive(NodeStatus status) {
  return status != NodeStatus::kIdle && status != NodeStatus::kSkipped;
}

}  // namespace evb::bt
