// A tree instance: its nodes, subtrees with their blackboards, its clock and observers.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "bt/blackboard.h"
#include "bt/node.h"
#include "bt/status.h"

namespace evb::bt {

class StatusObserver;

/// One instance of a <BehaviorTree> inside a tree (the main tree is subtrees()[0]).
struct SubtreeInstance {
  std::string tree_id;      // ID of its <BehaviorTree>
  std::string path_prefix;  // "" for the main tree, "Sub::4/" for a nested instance
  Blackboard::Ptr blackboard;
  TreeNode* root = nullptr;          // first node of its body
  TreeNode* subtree_node = nullptr;  // the SubTree node that includes it (nullptr for main)
};

/// A tree built by the Factory. Owns its nodes (in depth-first order, uid = index + 1), and
/// the clock that Timeout, Delay and Sleep read: the owner sets it (simulated time), so runs are
/// deterministic. Movable, not copyable; not thread-safe (one thread ticks it; others read
/// published TreeSnapshots).
class Tree {
 public:
  Tree();
  ~Tree();
  Tree(Tree&&) noexcept;
  Tree& operator=(Tree&&) noexcept;

  /// Ticks the root; ticks again at once while it is RUNNING and a node emitted a wake-up
  /// (BehaviorTree.CPP's tickOnce), at most kMaxWakeUpTicks times, so an endless loop of
  /// instant children (Repeat -1 over AlwaysSuccess) returns RUNNING instead of hanging the
  /// caller. A completed root is reset to IDLE afterwards.
  NodeStatus tickOnce();
  static constexpr int kMaxWakeUpTicks = 100000;
  /// Exactly one tick of the root, ignoring wake-ups.
  NodeStatus tickExactlyOnce();
  /// Halts every RUNNING node (deepest first) and resets the root.
  void haltTree();

  struct RunResult {
    NodeStatus status = NodeStatus::kIdle;
    long root_ticks = 0;
    std::uint64_t node_ticks = 0;          // node ticks (every executeTick) during the run
    bool node_tick_limit_reached = false;  // stopped by max_node_ticks while still RUNNING
  };
  /// Calls tickOnce() until the root stops RUNNING, max_root_ticks were done or, if
  /// max_node_ticks > 0, that many node ticks were done (checked after every tick of the root,
  /// also between tickOnce()'s wake-up re-ticks: an endless loop of instant children, such as
  /// Repeat num_cycles=-1 over AlwaysSuccess, does kMaxWakeUpTicks root ticks per tickOnce()).
  /// Between ticks the clock jumps to the next pending Delay/Timeout/Sleep deadline (headless
  /// runs of trees made of built-in nodes).
  RunResult runToCompletion(long max_root_ticks, std::uint64_t max_node_ticks = 0);
  /// The node-tick limit of `evbsort tree run` (its --max-node-ticks).
  static constexpr std::uint64_t kDefaultMaxNodeTicks = 10000000;
  /// BehaviorTree.CPP's tickWhileRunning on the simulated clock: runToCompletion's status.
  NodeStatus tickWhileRunning(long max_root_ticks = 1000000) {
    return runToCompletion(max_root_ticks).status;
  }

  TreeNode* rootNode() const;
  const std::vector<std::unique_ptr<TreeNode>>& nodes() const { return nodes_; }
  const std::vector<SubtreeInstance>& subtrees() const { return subtrees_; }
  Blackboard::Ptr rootBlackboard() const;
  TreeNode* nodeByUid(std::uint16_t uid) const;

  /// The tree clock (simulated time).
  void setTimeNs(std::int64_t now_ns);
  void setTime(double now_s);
  std::int64_t timeNs() const;
  double timeS() const;
  /// The earliest time a pending Delay, Timeout or Sleep needs a tick, or -1 if none.
  std::int64_t nextDeadlineNs() const;

  /// Observers are not owned; they must outlive the tree or be removed.
  void addObserver(StatusObserver* observer);
  void removeObserver(StatusObserver* observer);

  /// Visits nodes depth-first from the root.
  void applyVisitor(const std::function<void(TreeNode&, int depth)>& visitor) const;

  /// For the Factory: appends a node it built.
  TreeNode* adopt(std::unique_ptr<TreeNode> node);
  TreeContext* context() const { return context_.get(); }
  std::vector<SubtreeInstance>& mutableSubtrees() { return subtrees_; }
  void setEnums(std::shared_ptr<const EnumTable> enums);

 private:
  // tickOnce(), also ending the wake-up re-ticks once the tree's tick_count reaches
  // stop_at_tick_count (0: never).
  NodeStatus tickOnceUntil(std::uint64_t stop_at_tick_count);

  std::unique_ptr<TreeContext> context_;
  std::vector<std::unique_ptr<TreeNode>> nodes_;
  std::vector<SubtreeInstance> subtrees_;
  std::shared_ptr<const EnumTable> enums_;
};

}  // namespace evb::bt
