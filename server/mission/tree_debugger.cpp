#include "server/mission/tree_debugger.h"

#include <algorithm>
#include <charconv>

#include "bt/tree.h"

namespace evb::mission {
namespace {

BreakpointNode describe(const bt::TreeNode& node) {
  return {node.uid(), node.fullPath(), node.name(), node.registrationId()};
}

}  // namespace

std::vector<BreakpointNode> TreeDebugger::find(const bt::Tree& tree, const std::string& spec) {
  int uid = -1;
  const char* end = spec.data() + spec.size();
  if (auto [at, error] = std::from_chars(spec.data(), end, uid);
      error != std::errc() || at != end) {
    uid = -1;
  }
  std::vector<BreakpointNode> found;
  for (const auto& node : tree.nodes()) {
    if (node->uid() == uid || node->fullPath() == spec || node->name() == spec ||
        node->registrationId() == spec) {
      found.push_back(describe(*node));
    }
  }
  return found;
}

void TreeDebugger::add(const std::vector<BreakpointNode>& nodes) {
  for (const BreakpointNode& node : nodes) {
    if (uids_.insert(node.uid).second) nodes_.push_back(node);
  }
}

int TreeDebugger::remove(const std::vector<BreakpointNode>& nodes) {
  int removed = 0;
  for (const BreakpointNode& node : nodes) {
    if (uids_.erase(node.uid) == 0) continue;
    ++removed;
    std::erase_if(nodes_, [&](const BreakpointNode& known) { return known.uid == node.uid; });
  }
  return removed;
}

void TreeDebugger::clear() {
  uids_.clear();
  nodes_.clear();
}

std::vector<BreakpointNode> TreeDebugger::breakpoints() const { return nodes_; }

std::vector<std::string> TreeDebugger::retarget(const bt::Tree& tree) {
  std::vector<BreakpointNode> kept;
  std::vector<std::string> dropped;
  for (const BreakpointNode& old : nodes_) {
    const auto same_path =
        std::find_if(tree.nodes().begin(), tree.nodes().end(),
                     [&](const auto& node) { return node->fullPath() == old.path; });
    if (same_path == tree.nodes().end()) {
      dropped.push_back(old.path);
    } else {
      kept.push_back(describe(**same_path));
    }
  }
  clear();
  add(kept);
  hit_.reset();
  return dropped;
}

void TreeDebugger::onStatusChange(const bt::StatusChange& change) {
  // A node starts when it leaves IDLE (to RUNNING, or straight to its result in one tick).
  if (hit_ || change.previous != bt::NodeStatus::kIdle || change.status == bt::NodeStatus::kIdle) {
    return;
  }
  const bool on_breakpoint = uids_.contains(change.uid);
  if (!on_breakpoint && !stepping_) return;
  hit_ = BreakpointHit{describe(*change.node), static_cast<double>(change.time_ns) * 1e-9,
                       !on_breakpoint};
  stepping_ = false;
}

std::optional<BreakpointHit> TreeDebugger::takeHit() {
  std::optional<BreakpointHit> hit = std::move(hit_);
  hit_.reset();
  return hit;
}

}  // namespace evb::mission
