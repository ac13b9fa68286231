// TreeNode: conditions, halting, notification; StatefulActionNode; Tree.
#include "bt/node.h"

#include <algorithm>
#include <cmath>

#include "bt/observer.h"
#include "bt/tree.h"

namespace evb::bt {

std::string_view toString(NodeKind kind) {
  switch (kind) {
    case NodeKind::kAction:
      return "Action";
    case NodeKind::kCondition:
      return "Condition";
    case NodeKind::kControl:
      return "Control";
    case NodeKind::kDecorator:
      return "Decorator";
    case NodeKind::kSubTree:
      return "SubTree";
  }
  return "Action";
}

namespace detail {
bool lookupEnum(const EnumTable* enums, const Any& value, std::int64_t& out) {
  if (enums == nullptr || !value.isString()) return false;
  const auto it = enums->find(*value.stringPtr());
  if (it == enums->end()) return false;
  out = it->second;
  return true;
}
}  // namespace detail

TreeNode::TreeNode(std::string name, NodeConfig config)
    : ctx_(config.context), conditions_(config.conditions.get()) {
  cold_ = std::make_unique<Cold>(Cold{std::move(config), std::move(name)});
  if (ctx_ == nullptr) throw BtError("node '" + cold_->name + "' built without a tree context");
}

TreeNode::~TreeNode() = default;

NodeStatus TreeNode::executeTickWithConditions() {
  const NodeConditions& c = *conditions_;
  Blackboard& bb = *cold_->config.blackboard;
  NodeStatus status = status_;
  bool decided = false;
  // Pre-conditions, in BehaviorTree.CPP's order (_failureIf, _successIf, _skipIf, _while).
  for (int i = 0; i < NodeConditions::kPreCount && !decided; ++i) {
    const Script& script = c.pre[static_cast<std::size_t>(i)];
    if (!script.valid()) continue;
    if (status_ == NodeStatus::kIdle || status_ == NodeStatus::kSkipped) {
      const bool value = Script::truth(script.evaluate(bb, ctx_->enums));
      if (value) {
        if (i == NodeConditions::kFailureIf) {
          status = NodeStatus::kFailure;
          decided = true;
        } else if (i == NodeConditions::kSuccessIf) {
          status = NodeStatus::kSuccess;
          decided = true;
        } else if (i == NodeConditions::kSkipIf) {
          status = NodeStatus::kSkipped;
          decided = true;
        }
      } else if (i == NodeConditions::kWhileTrue) {
        status = NodeStatus::kSkipped;
        decided = true;
      }
    } else if (status_ == NodeStatus::kRunning && i == NodeConditions::kWhileTrue) {
      if (!Script::truth(script.evaluate(bb, ctx_->enums))) {
        haltNode();
        status = NodeStatus::kSkipped;
        decided = true;
      }
    }
  }
  if (!decided) status = tick();
  if (isCompleted(status)) {
    if (status == NodeStatus::kSuccess && c.post[NodeConditions::kOnSuccess].valid()) {
      c.post[NodeConditions::kOnSuccess].evaluate(bb, ctx_->enums);
    } else if (status == NodeStatus::kFailure && c.post[NodeConditions::kOnFailure].valid()) {
      c.post[NodeConditions::kOnFailure].evaluate(bb, ctx_->enums);
    }
    if (c.post[NodeConditions::kAlways].valid()) {
      c.post[NodeConditions::kAlways].evaluate(bb, ctx_->enums);
    }
  }
  // A skipped node stays IDLE; its parent is told SKIPPED.
  if (status != NodeStatus::kSkipped) setStatus(status);
  return status;
}

void TreeNode::haltNode() {
  halt();
  if (conditions_ != nullptr && conditions_->post[NodeConditions::kOnHalted].valid()) {
    conditions_->post[NodeConditions::kOnHalted].evaluate(*cold_->config.blackboard, ctx_->enums);
  }
}

void TreeNode::notify(NodeStatus previous, NodeStatus status) {
  StatusChange change;
  change.node = this;
  change.uid = cold_->config.uid;
  change.path = cold_->config.path;
  change.previous = previous;
  change.status = status;
  change.time_ns = ctx_->now_ns;
  for (StatusObserver* observer : ctx_->observers) observer->onStatusChange(change);
}

int TreeNode::portIndex(std::string_view port) const {
  for (std::size_t i = 0; i < cold_->config.ports.size(); ++i) {
    if (cold_->config.ports[i].info.name == port) return static_cast<int>(i);
  }
  return -1;
}

std::string TreeNode::missingPortMessage(std::string_view port) const {
  return "node '" + cold_->name + "' (" + cold_->config.registration_id + ") has no port '" +
         std::string(port) + "'";
}

std::string TreeNode::portErrorMessage(const PortBinding& port, std::string_view what) const {
  std::string where = port.entry != nullptr ? " (blackboard key '" + port.key + "')" : "";
  return "node '" + cold_->name + "' (" + cold_->config.registration_id + "), port '" +
         port.info.name + "'" + where + ": " + std::string(what);
}

// ---------------------------------------------------------------- StatefulActionNode

NodeStatus StatefulActionNode::tick() {
  const NodeStatus previous = status();
  if (previous == NodeStatus::kIdle) {
    halt_requested_ = false;
    const NodeStatus status = onStart();
    if (status == NodeStatus::kIdle) {
      throw BtError("StatefulActionNode '" + name() + "': onStart() must not return IDLE");
    }
    return status;
  }
  if (previous == NodeStatus::kRunning) {
    const NodeStatus status = onRunning();
    if (status == NodeStatus::kIdle) {
      throw BtError("StatefulActionNode '" + name() + "': onRunning() must not return IDLE");
    }
    return status;
  }
  return previous;
}

void StatefulActionNode::halt() {
  halt_requested_ = true;
  if (status() == NodeStatus::kRunning) onHalted();
  resetStatus();
}

// ---------------------------------------------------------------- Tree

Tree::Tree() : context_(std::make_unique<TreeContext>()) {}
Tree::~Tree() = default;
Tree::Tree(Tree&&) noexcept = default;
Tree& Tree::operator=(Tree&&) noexcept = default;

TreeNode* Tree::rootNode() const { return nodes_.empty() ? nullptr : nodes_.front().get(); }

Blackboard::Ptr Tree::rootBlackboard() const {
  return subtrees_.empty() ? nullptr : subtrees_.front().blackboard;
}

TreeNode* Tree::nodeByUid(std::uint16_t uid) const {
  if (uid == 0 || uid > nodes_.size()) return nullptr;
  return nodes_[uid - 1u].get();
}

NodeStatus Tree::tickExactlyOnce() {
  TreeNode* root = rootNode();
  if (root == nullptr) throw BtError("the tree is empty");
  const NodeStatus status = root->executeTick();
  if (isCompleted(status)) root->resetStatus();
  return status;
}

NodeStatus Tree::tickOnce() { return tickOnceUntil(0); }

NodeStatus Tree::tickOnceUntil(std::uint64_t stop_at_tick_count) {
  TreeNode* root = rootNode();
  if (root == nullptr) throw BtError("the tree is empty");
  NodeStatus status = root->executeTick();
  // A node that yielded to stay interruptible (Repeat, Retry, SequenceWithMemory, Delay 0)
  // asked for another tick at once.
  for (int again = 0;
       status == NodeStatus::kRunning && context_->wake_up && again < kMaxWakeUpTicks; ++again) {
    if (stop_at_tick_count != 0 && context_->tick_count >= stop_at_tick_count) break;
    context_->wake_up = false;
    status = root->executeTick();
  }
  if (isCompleted(status)) root->resetStatus();
  return status;
}

void Tree::haltTree() {
  TreeNode* root = rootNode();
  if (root == nullptr) return;
  if (root->status() == NodeStatus::kRunning) root->haltNode();
  root->resetStatus();
  context_->wake_up = false;
}

Tree::RunResult Tree::runToCompletion(long max_root_ticks, std::uint64_t max_node_ticks) {
  RunResult result;
  const std::uint64_t start = context_->tick_count;
  const std::uint64_t stop_at = max_node_ticks == 0 ? 0 : start + max_node_ticks;
  while (result.root_ticks < max_root_ticks) {
    result.status = tickOnceUntil(stop_at);
    ++result.root_ticks;
    result.node_ticks = context_->tick_count - start;
    if (result.status != NodeStatus::kRunning) break;
    if (stop_at != 0 && context_->tick_count >= stop_at) {
      result.node_tick_limit_reached = true;
      break;
    }
    const std::int64_t deadline = nextDeadlineNs();
    if (deadline > context_->now_ns) context_->now_ns = deadline;
  }
  return result;
}

void Tree::setTimeNs(std::int64_t now_ns) { context_->now_ns = now_ns; }
void Tree::setTime(double now_s) {
  context_->now_ns = static_cast<std::int64_t>(std::llround(now_s * 1e9));
}
std::int64_t Tree::timeNs() const { return context_->now_ns; }
double Tree::timeS() const { return static_cast<double>(context_->now_ns) * 1e-9; }

std::int64_t Tree::nextDeadlineNs() const {
  std::int64_t best = -1;
  for (const TreeNode* node : context_->timed_nodes) {
    const std::int64_t deadline = node->pendingDeadlineNs();
    if (deadline >= 0 && (best < 0 || deadline < best)) best = deadline;
  }
  return best;
}

void Tree::addObserver(StatusObserver* observer) {
  context_->observers.push_back(observer);
  context_->observer_count = context_->observers.size();
}

void Tree::removeObserver(StatusObserver* observer) {
  auto& list = context_->observers;
  list.erase(std::remove(list.begin(), list.end(), observer), list.end());
  context_->observer_count = list.size();
}

void Tree::applyVisitor(const std::function<void(TreeNode&, int depth)>& visitor) const {
  struct Walker {
    const std::function<void(TreeNode&, int)>& visit;
    void walk(TreeNode* node, int depth) const {
      visit(*node, depth);
      for (std::size_t i = 0; i < node->childrenCount(); ++i) walk(node->child(i), depth + 1);
    }
  };
  if (TreeNode* root = rootNode()) Walker{visitor}.walk(root, 0);
}

TreeNode* Tree::adopt(std::unique_ptr<TreeNode> node) {
  nodes_.push_back(std::move(node));
  return nodes_.back().get();
}

void Tree::setEnums(std::shared_ptr<const EnumTable> enums) {
  enums_ = std::move(enums);
  context_->enums = enums_.get();
}

}  // namespace evb::bt
