// Breakpoints on a running tree, as a debugger has them: the run pauses when a node with a
// breakpoint starts (leaves IDLE), and a step pauses it at the next node that starts.
#pragma once

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "bt/observer.h"

namespace evb::bt {
class Tree;
}  // namespace evb::bt

namespace evb::mission {

/// A node of the tree as breakpoints name it.
struct BreakpointNode {
  std::uint16_t uid = 0;
  std::string path;  // unique in the tree
  std::string name;
  std::string type;  // registration ID
};

/// Where a breakpoint (or a step) stopped the tree.
struct BreakpointHit {
  BreakpointNode node;
  double sim_time_s = 0.0;
  bool by_step = false;  // the first node to start after a step, not a breakpoint
};

/// Observes one tree (the one it is attached to). Not thread-safe: it lives on the ticking thread.
class TreeDebugger : public bt::StatusObserver {
 public:
  /// The nodes `spec` names: its uid, full path, name or registration ID (every match, so
  /// "Grasp" names the Grasp node of every class subtree). Empty when none.
  static std::vector<BreakpointNode> find(const bt::Tree& tree, const std::string& spec);

  void add(const std::vector<BreakpointNode>& nodes);
  /// Removes the breakpoints on these nodes; returns how many there were.
  int remove(const std::vector<BreakpointNode>& nodes);
  void clear();
  std::vector<BreakpointNode> breakpoints() const;
  bool has(std::uint16_t uid) const { return uids_.contains(uid); }

  /// The next node to start stops the tree (a step), whether or not it has a breakpoint.
  void stepToNextNode() { stepping_ = true; }

  /// The tree is replaced: breakpoints move to the nodes of `tree` with the same path; those
  /// with no such node are dropped (their paths are returned).
  std::vector<std::string> retarget(const bt::Tree& tree);

  void onStatusChange(const bt::StatusChange& change) override;
  /// The first stop since the last call (the run pauses once the tick that hit it ends).
  std::optional<BreakpointHit> takeHit();

 private:
  std::set<std::uint16_t> uids_;
  std::vector<BreakpointNode> nodes_;  // the breakpoints, in the order they were set
  bool stepping_ = false;
  std::optional<BreakpointHit> hit_;
};

}  // namespace evb::mission
