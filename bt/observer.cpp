// JSON-lines logger and live snapshot of a tree.
#include "bt/observer.h"

#include <nlohmann/json.hpp>
#include <ostream>

#include "bt/tree.h"

namespace evb::bt {

void JsonLinesLogger::onStatusChange(const StatusChange& change) {
  nlohmann::json line = {{"t", static_cast<double>(change.time_ns) * 1e-9},
                         {"uid", change.uid},
                         {"path", std::string(change.path)},
                         {"id", change.node != nullptr ? change.node->registrationId() : ""},
                         {"prev", std::string(toString(change.previous))},
                         {"status", std::string(toString(change.status))}};
  out_ << line.dump() << '\n';
}

SnapshotObserver::SnapshotObserver(const Tree& tree) : tree_(tree) {
  snapshot_.nodes.resize(tree.nodes().size());
  subtree_of_node_.assign(tree.nodes().size(), 0);
  // Parent links and depth from a walk of the tree.
  struct Walk {
    SnapshotObserver& self;
    void go(const TreeNode& node, std::uint16_t parent, int depth) {
      NodeSnapshot& s = self.snapshot_.nodes[node.uid() - 1u];
      s.uid = node.uid();
      s.parent_uid = parent;
      s.depth = depth;
      s.id = node.registrationId();
      s.name = node.name();
      s.path = node.fullPath();
      s.status = node.status();
      for (std::size_t i = 0; i < node.childrenCount(); ++i)
        go(*node.child(i), node.uid(), depth + 1);
    }
  };
  if (const TreeNode* root = tree.rootNode()) Walk{*this}.go(*root, 0, 0);
  for (std::size_t i = 0; i < tree.subtrees().size(); ++i) {
    const SubtreeInstance& instance = tree.subtrees()[i];
    SubtreeSnapshot s;
    s.tree_id = instance.tree_id;
    s.path_prefix = instance.path_prefix;
    const TreeNode* top = instance.subtree_node != nullptr ? instance.subtree_node : instance.root;
    s.root_uid = top != nullptr ? top->uid() : 0;
    snapshot_.subtrees.push_back(s);
  }
  // Innermost subtree of each node: instances are created in depth-first order, so a later
  // instance whose prefix matches is nested deeper.
  for (std::size_t n = 0; n < snapshot_.nodes.size(); ++n) {
    const std::string& path = snapshot_.nodes[n].path;
    for (std::size_t i = 1; i < tree.subtrees().size(); ++i) {
      const std::string& prefix = tree.subtrees()[i].path_prefix;
      if (path.compare(0, prefix.size(), prefix) == 0) subtree_of_node_[n] = static_cast<int>(i);
    }
  }
}

void SnapshotObserver::onStatusChange(const StatusChange& change) {
  if (change.uid == 0 || change.uid > snapshot_.nodes.size()) return;
  NodeSnapshot& s = snapshot_.nodes[change.uid - 1u];
  s.status = change.status;
  s.last_change_ns = change.time_ns;
  snapshot_.time_ns = change.time_ns;
  if (change.status == NodeStatus::kRunning && s.running_since_ns < 0) {
    s.running_since_ns = change.time_ns;
  } else if (change.status != NodeStatus::kRunning && s.running_since_ns >= 0) {
    const double dt = static_cast<double>(change.time_ns - s.running_since_ns) * 1e-9;
    s.running_time_s += dt;
    s.running_since_ns = -1;
    for (SubtreeSnapshot& sub : snapshot_.subtrees) {
      if (sub.root_uid == change.uid) sub.running_time_s += dt;
    }
  }
  if (change.status == NodeStatus::kSuccess) ++s.success_count;
  if (change.status == NodeStatus::kFailure) {
    ++s.failure_count;
    ++snapshot_.subtrees[static_cast<std::size_t>(subtree_of_node_[change.uid - 1u])].failure_count;
  }
  if (change.previous == NodeStatus::kRunning && change.status == NodeStatus::kIdle) ++s.halt_count;
}

TreeSnapshot SnapshotObserver::snapshot() const {
  TreeSnapshot out = snapshot_;
  out.time_ns = tree_.timeNs();
  for (NodeSnapshot& s : out.nodes) {
    if (s.running_since_ns >= 0) {
      const double dt = static_cast<double>(out.time_ns - s.running_since_ns) * 1e-9;
      s.running_time_s += dt;
      for (SubtreeSnapshot& sub : out.subtrees) {
        if (sub.root_uid == s.uid) sub.running_time_s += dt;
      }
    }
  }
  return out;
}

std::vector<std::uint16_t> TreeSnapshot::activeLeaves() const {
  std::vector<bool> has_running_child(nodes.size() + 1, false);
  for (const NodeSnapshot& s : nodes) {
    if (s.status == NodeStatus::kRunning && s.parent_uid != 0)
      has_running_child[s.parent_uid] = true;
  }
  std::vector<std::uint16_t> out;
  for (const NodeSnapshot& s : nodes) {
    if (s.status == NodeStatus::kRunning && !has_running_child[s.uid]) out.push_back(s.uid);
  }
  return out;
}

std::string TreeSnapshot::toJson() const {
  nlohmann::json nodes_json = nlohmann::json::array();
  for (const NodeSnapshot& s : nodes) {
    nodes_json.push_back({{"uid", s.uid},
                          {"parent", s.parent_uid},
                          {"depth", s.depth},
                          {"id", s.id},
                          {"name", s.name},
                          {"path", s.path},
                          {"status", std::string(toString(s.status))},
                          {"successes", s.success_count},
                          {"failures", s.failure_count},
                          {"halts", s.halt_count},
                          {"running_time_s", s.running_time_s}});
  }
  nlohmann::json subtrees_json = nlohmann::json::array();
  for (const SubtreeSnapshot& s : subtrees) {
    subtrees_json.push_back({{"tree_id", s.tree_id},
                             {"path", s.path_prefix},
                             {"uid", s.root_uid},
                             {"running_time_s", s.running_time_s},
                             {"failures", s.failure_count}});
  }
  return nlohmann::json({{"time_s", static_cast<double>(time_ns) * 1e-9},
                         {"active", activeLeaves()},
                         {"nodes", nodes_json},
                         {"subtrees", subtrees_json}})
      .dump();
}

}  // namespace evb::bt
