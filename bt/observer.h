// Observation of a running tree: the observer interface, a JSON-lines logger and a live
// snapshot with per-node statuses, failure counts and time spent per subtree.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

#include "bt/status.h"

namespace evb::bt {

class Tree;
class TreeNode;

/// One status change of one node.
struct StatusChange {
  const TreeNode* node = nullptr;
  std::uint16_t uid = 0;
  std::string_view path;
  NodeStatus previous = NodeStatus::kIdle;
  NodeStatus status = NodeStatus::kIdle;
  std::int64_t time_ns = 0;  // tree time
};

/// Receives every status change of the tree it is added to (Tree::addObserver), synchronously
/// in the ticking thread.
class StatusObserver {
 public:
  virtual ~StatusObserver() = default;
  virtual void onStatusChange(const StatusChange& change) = 0;
};

/// Writes one JSON object a line per status change:
/// {"t":1.25,"uid":3,"path":"Main/Seq::3","id":"Sequence","prev":"IDLE","status":"RUNNING"}.
class JsonLinesLogger : public StatusObserver {
 public:
  explicit JsonLinesLogger(std::ostream& out) : out_(out) {}
  void onStatusChange(const StatusChange& change) override;

 private:
  std::ostream& out_;
};

/// Statuses and counters of one node in a TreeSnapshot.
struct NodeSnapshot {
  std::uint16_t uid = 0;
  std::uint16_t parent_uid = 0;  // 0 for the root
  int depth = 0;
  std::string id;  // registration ID
  std::string name;
  std::string path;
  NodeStatus status = NodeStatus::kIdle;
  std::uint64_t success_count = 0;
  std::uint64_t failure_count = 0;
  std::uint64_t halt_count = 0;  // RUNNING -> IDLE
  double running_time_s = 0.0;   // tree time spent RUNNING (closed intervals + current)
  std::int64_t running_since_ns = -1;
  std::int64_t last_change_ns = 0;
};

/// Time and outcomes of one subtree instance.
struct SubtreeSnapshot {
  std::string tree_id;
  std::string path_prefix;
  std::uint16_t root_uid = 0;  // the SubTree node (or the main root)
  double running_time_s = 0.0;
  std::uint64_t failure_count = 0;  // FAILURE answers of the nodes directly inside it
};

/// A live picture of a tree: every node with its status and counters, every subtree with its
/// time. Plain data (copy it to publish); toJson() for the web view.
struct TreeSnapshot {
  std::vector<NodeSnapshot> nodes;  // index = uid - 1
  std::vector<SubtreeSnapshot> subtrees;
  std::int64_t time_ns = 0;
  /// Uids of the RUNNING nodes none of whose children runs (what the tree is doing now).
  std::vector<std::uint16_t> activeLeaves() const;
  std::string toJson() const;
};

/// Observer that keeps a TreeSnapshot up to date.
class SnapshotObserver : public StatusObserver {
 public:
  explicit SnapshotObserver(const Tree& tree);
  void onStatusChange(const StatusChange& change) override;
  /// The snapshot with running times brought up to the tree's current time.
  TreeSnapshot snapshot() const;

 private:
  const Tree& tree_;
  TreeSnapshot snapshot_;
  std::vector<int> subtree_of_node_;  // index into subtrees (innermost)
};

}  // namespace evb::bt
