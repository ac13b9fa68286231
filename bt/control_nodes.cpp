// The built-in control nodes (Sequence, Fallback, Parallel, IfThenElse, WhileDoElse, Switch and
// their variants), with BehaviorTree.CPP 4.x semantics (tick order, halting, SKIPPED).
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "bt/detail/builtin_nodes.h"
#include "bt/factory.h"
#include "bt/node.h"

namespace evb::bt {

namespace {

using builtin::idleChild;
using builtin::isLiteralPort;
using builtin::requiredInput;

class SequenceNode : public ControlNode {
 public:
  SequenceNode(const std::string& name, const NodeConfig& config, bool async = false)
      : ControlNode(name, config), async_(async) {}

 protected:
  NodeStatus tick() override {
    const std::size_t count = children_.size();
    if (!isActive(status())) skipped_ = 0;
    setStatus(NodeStatus::kRunning);
    while (index_ < count) {
      TreeNode* child = children_[index_];
      const NodeStatus previous = child->status();
      switch (child->executeTick()) {
        case NodeStatus::kRunning:
          return NodeStatus::kRunning;
        case NodeStatus::kFailure:
          resetChildren();
          index_ = 0;
          return NodeStatus::kFailure;
        case NodeStatus::kSuccess:
          ++index_;
          if (async_ && previous == NodeStatus::kIdle && index_ < count) {
            emitWakeUpSignal();
            return NodeStatus::kRunning;
          }
          break;
        case NodeStatus::kSkipped:
          ++index_;
          ++skipped_;
          break;
        case NodeStatus::kIdle:
          idleChild(*this);
      }
    }
    const bool all_skipped = skipped_ == count;
    resetChildren();
    index_ = 0;
    skipped_ = 0;
    return all_skipped ? NodeStatus::kSkipped : NodeStatus::kSuccess;
  }
  void halt() override {
    index_ = 0;
    skipped_ = 0;
    ControlNode::halt();
  }

 private:
  std::size_t index_ = 0;
  std::size_t skipped_ = 0;
  bool async_;
};

class SequenceWithMemoryNode : public ControlNode {
 public:
  using ControlNode::ControlNode;

 protected:
  NodeStatus tick() override {
    const std::size_t count = children_.size();
    if (!isActive(status())) skipped_ = 0;
    setStatus(NodeStatus::kRunning);
    while (index_ < count) {
      TreeNode* child = children_[index_];
      const NodeStatus previous = child->status();
      switch (child->executeTick()) {
        case NodeStatus::kRunning:
          return NodeStatus::kRunning;
        case NodeStatus::kFailure:
          // The index is kept: the next tick resumes at the failed child.
          for (std::size_t i = index_; i < count; ++i) haltChild(i);
          return NodeStatus::kFailure;
        case NodeStatus::kSuccess:
          ++index_;
          if (previous == NodeStatus::kIdle && index_ < count) {
            emitWakeUpSignal();
            return NodeStatus::kRunning;
          }
          break;
        case NodeStatus::kSkipped:
          ++index_;
          ++skipped_;
          break;
        case NodeStatus::kIdle:
          idleChild(*this);
      }
    }
    const bool all_skipped = skipped_ == count;
    resetChildren();
    index_ = 0;
    skipped_ = 0;
    return all_skipped ? NodeStatus::kSkipped : NodeStatus::kSuccess;
  }
  // As in BehaviorTree.CPP, halting does not forget which child comes next.
  void halt() override { ControlNode::halt(); }

 private:
  std::size_t index_ = 0;
  std::size_t skipped_ = 0;
};

class FallbackNode : public ControlNode {
 public:
  using ControlNode::ControlNode;

 protected:
  NodeStatus tick() override {
    const std::size_t count = children_.size();
    if (!isActive(status())) skipped_ = 0;
    setStatus(NodeStatus::kRunning);
    while (index_ < count) {
      switch (children_[index_]->executeTick()) {
        case NodeStatus::kRunning:
          return NodeStatus::kRunning;
        case NodeStatus::kSuccess:
          resetChildren();
          index_ = 0;
          return NodeStatus::kSuccess;
        case NodeStatus::kFailure:
          ++index_;
          break;
        case NodeStatus::kSkipped:
          ++index_;
          ++skipped_;
          break;
        case NodeStatus::kIdle:
          idleChild(*this);
      }
    }
    const bool all_skipped = skipped_ == count;
    resetChildren();
    index_ = 0;
    skipped_ = 0;
    return all_skipped ? NodeStatus::kSkipped : NodeStatus::kFailure;
  }
  void halt() override {
    index_ = 0;
    skipped_ = 0;
    ControlNode::halt();
  }

 private:
  std::size_t index_ = 0;
  std::size_t skipped_ = 0;
};

// ReactiveSequence (sequence=true) and ReactiveFallback: every tick starts from the first child;
// when a child is RUNNING all the others are halted.
class ReactiveNode : public ControlNode {
 public:
  ReactiveNode(const std::string& name, const NodeConfig& config, bool sequence)
      : ControlNode(name, config), sequence_(sequence) {}

 protected:
  NodeStatus tick() override {
    bool all_skipped = true;
    if (status() == NodeStatus::kIdle) running_child_ = -1;
    setStatus(NodeStatus::kRunning);
    const NodeStatus stop = sequence_ ? NodeStatus::kFailure : NodeStatus::kSuccess;
    for (std::size_t i = 0; i < children_.size(); ++i) {
      const NodeStatus child_status = children_[i]->executeTick();
      all_skipped = all_skipped && child_status == NodeStatus::kSkipped;
      switch (child_status) {
        case NodeStatus::kRunning:
          for (std::size_t j = 0; j < children_.size(); ++j) {
            if (j != i) haltChild(j);
          }
          if (running_child_ == -1) running_child_ = static_cast<int>(i);
          return NodeStatus::kRunning;
        case NodeStatus::kSuccess:
        case NodeStatus::kFailure:
          if (child_status == stop) {
            resetChildren();
            return stop;
          }
          break;
        case NodeStatus::kSkipped:
          haltChild(i);
          break;
        case NodeStatus::kIdle:
          idleChild(*this);
      }
    }
    resetChildren();
    if (all_skipped) return NodeStatus::kSkipped;
    return sequence_ ? NodeStatus::kSuccess : NodeStatus::kFailure;
  }
  void halt() override {
    running_child_ = -1;
    ControlNode::halt();
  }

 private:
  bool sequence_;
  int running_child_ = -1;
};

class ParallelNode : public ControlNode {
 public:
  ParallelNode(const std::string& name, const NodeConfig& config)
      : ControlNode(name, config),
        literal_thresholds_(isLiteralPort(*this, 0) && isLiteralPort(*this, 1)) {
    if (literal_thresholds_) {
      success_threshold_ = requiredInput<int>(*this, 0);
      failure_threshold_ = requiredInput<int>(*this, 1);
    }
  }
  static PortsList providedPorts() {
    return {InputPort<int>("success_count", -1,
                           "number of children that need to succeed to trigger a SUCCESS"),
            InputPort<int>("failure_count", 1,
                           "number of children that need to fail to trigger a FAILURE")};
  }

 protected:
  NodeStatus tick() override {
    if (!literal_thresholds_) {
      success_threshold_ = requiredInput<int>(*this, 0);
      failure_threshold_ = requiredInput<int>(*this, 1);
    }
    const std::size_t count = children_.size();
    if (completed_.size() != count) completed_.assign(count, 0);
    const std::size_t required_success = threshold(success_threshold_);
    const std::size_t required_failure = threshold(failure_threshold_);
    if (count < required_success) {
      throw BtError("Parallel '" + name() +
                    "': fewer children than success_count, it can never succeed");
    }
    if (count < required_failure) {
      throw BtError("Parallel '" + name() +
                    "': fewer children than failure_count, it can never fail");
    }
    setStatus(NodeStatus::kRunning);
    std::size_t skipped = 0;
    for (std::size_t i = 0; i < count; ++i) {
      if (completed_[i] == 0) {
        switch (children_[i]->executeTick()) {
          case NodeStatus::kSkipped:
            ++skipped;
            break;
          case NodeStatus::kSuccess:
            completed_[i] = 1;
            ++success_count_;
            break;
          case NodeStatus::kFailure:
            completed_[i] = 1;
            ++failure_count_;
            break;
          case NodeStatus::kRunning:
            break;
          case NodeStatus::kIdle:
            idleChild(*this);
        }
      }
      if (success_count_ >= required_success ||
          (success_threshold_ < 0 && success_count_ + skipped >= required_success)) {
        clear();
        resetChildren();
        return NodeStatus::kSuccess;
      }
      if (count - failure_count_ < required_success || failure_count_ == required_failure) {
        clear();
        resetChildren();
        return NodeStatus::kFailure;
      }
    }
    return skipped == count ? NodeStatus::kSkipped : NodeStatus::kRunning;
  }
  void halt() override {
    clear();
    ControlNode::halt();
  }

 private:
  // Negative thresholds count from the end: -1 = all children.
  std::size_t threshold(int value) const {
    if (value < 0) {
      const int n = static_cast<int>(children_.size()) + value + 1;
      return static_cast<std::size_t>(n > 0 ? n : 0);
    }
    return static_cast<std::size_t>(value);
  }
  void clear() {
    std::fill(completed_.begin(), completed_.end(), 0);
    success_count_ = 0;
    failure_count_ = 0;
  }
  std::vector<std::uint8_t> completed_;
  std::size_t success_count_ = 0;
  std::size_t failure_count_ = 0;
  bool literal_thresholds_;
  int success_threshold_ = -1;
  int failure_threshold_ = 1;
};

class ParallelAllNode : public ControlNode {
 public:
  ParallelAllNode(const std::string& name, const NodeConfig& config)
      : ControlNode(name, config), literal_(isLiteralPort(*this, 0)) {
    if (literal_) max_failures_ = requiredInput<int>(*this, 0);
  }
  static PortsList providedPorts() {
    return {InputPort<int>("max_failures", 1,
                           "If the number of children returning FAILURE exceeds this value, "
                           "ParallelAll returns FAILURE")};
  }

 protected:
  NodeStatus tick() override {
    const int max_failures = literal_ ? max_failures_ : requiredInput<int>(*this, 0);
    const std::size_t count = children_.size();
    if (completed_.size() != count) completed_.assign(count, 0);
    std::size_t failure_threshold = 0;
    if (max_failures < 0) {
      const int n = static_cast<int>(count) + max_failures + 1;
      failure_threshold = static_cast<std::size_t>(n > 0 ? n : 0);
    } else {
      failure_threshold = static_cast<std::size_t>(max_failures);
    }
    if (count < failure_threshold) {
      throw BtError("ParallelAll '" + name() +
                    "': fewer children than max_failures, it can never fail");
    }
    setStatus(NodeStatus::kRunning);
    std::size_t skipped = 0;
    for (std::size_t i = 0; i < count; ++i) {
      if (completed_[i] != 0) continue;
      switch (children_[i]->executeTick()) {
        case NodeStatus::kSuccess:
          completed_[i] = 1;
          ++completed_count_;
          break;
        case NodeStatus::kFailure:
          completed_[i] = 1;
          ++completed_count_;
          ++failure_count_;
          break;
        case NodeStatus::kRunning:
          break;
        case NodeStatus::kSkipped:
          ++skipped;
          break;
        case NodeStatus::kIdle:
          idleChild(*this);
      }
    }
    if (skipped == count) return NodeStatus::kSkipped;
    if (skipped + completed_count_ >= count) {
      resetChildren();
      const NodeStatus result =
          failure_count_ >= failure_threshold ? NodeStatus::kFailure : NodeStatus::kSuccess;
      clear();
      return result;
    }
    return NodeStatus::kRunning;
  }
  void halt() override {
    clear();
    ControlNode::halt();
  }

 private:
  void clear() {
    std::fill(completed_.begin(), completed_.end(), 0);
    completed_count_ = 0;
    failure_count_ = 0;
  }
  std::vector<std::uint8_t> completed_;
  std::size_t completed_count_ = 0;
  std::size_t failure_count_ = 0;
  bool literal_;
  int max_failures_ = 1;
};

class IfThenElseNode : public ControlNode {
 public:
  using ControlNode::ControlNode;

 protected:
  NodeStatus tick() override {
    const std::size_t count = children_.size();
    if (count != 2 && count != 3) {
      throw BtError("IfThenElse '" + name() + "' must have 2 or 3 children");
    }
    setStatus(NodeStatus::kRunning);
    if (index_ == 0) {
      const NodeStatus condition = children_[0]->executeTick();
      if (condition == NodeStatus::kRunning) return condition;
      if (condition == NodeStatus::kSuccess) {
        index_ = 1;
      } else if (condition == NodeStatus::kFailure) {
        if (count == 3) {
          index_ = 2;
        } else {
          return condition;
        }
      }
    }
    if (index_ > 0) {
      const NodeStatus status = children_[index_]->executeTick();
      if (status == NodeStatus::kRunning) return status;
      resetChildren();
      index_ = 0;
      return status;
    }
    throw BtError("IfThenElse '" + name() + "': the condition returned " +
                  std::string(toString(children_[0]->status())));
  }
  void halt() override {
    index_ = 0;
    ControlNode::halt();
  }

 private:
  std::size_t index_ = 0;
};

class WhileDoElseNode : public ControlNode {
 public:
  using ControlNode::ControlNode;

 protected:
  NodeStatus tick() override {
    const std::size_t count = children_.size();
    if (count != 2 && count != 3) {
      throw BtError("WhileDoElse '" + name() + "' must have 2 or 3 children");
    }
    setStatus(NodeStatus::kRunning);
    const NodeStatus condition = children_[0]->executeTick();
    if (condition == NodeStatus::kRunning) return condition;
    NodeStatus status = NodeStatus::kIdle;
    if (condition == NodeStatus::kSuccess) {
      if (count == 3) haltChild(2);
      status = children_[1]->executeTick();
    } else if (condition == NodeStatus::kFailure) {
      if (count == 3) {
        haltChild(1);
        status = children_[2]->executeTick();
      } else {
        status = NodeStatus::kFailure;
      }
    }
    if (status == NodeStatus::kRunning) return status;
    resetChildren();
    return status;
  }
};

// Switch2..Switch6: ticks the child whose case_N equals `variable` (as text, number or scripting
// enum), else the last (default) child; a child RUNNING before a change of case is halted.
bool caseMatches(const std::string& a, const std::string& b, const EnumTable* enums) {
  if (a == b) return true;
  auto number = [enums](const std::string& text, double& out) {
    if (enums != nullptr) {
      const auto it = enums->find(text);
      if (it != enums->end()) {
        out = static_cast<double>(it->second);
        return true;
      }
    }
    try {
      out = detail::parseDouble(text);
      return true;
    } catch (const BtError&) {
      return false;
    }
  };
  double x = 0.0, y = 0.0;
  return number(a, x) && number(b, y) && x == y;
}

template <int kCases>
class SwitchNode : public ControlNode {
 public:
  using ControlNode::ControlNode;
  static PortsList providedPorts() {
    PortsList ports = {InputPort<std::string>("variable")};
    for (int i = 1; i <= kCases; ++i)
      ports.push_back(InputPort<std::string>("case_" + std::to_string(i)));
    return ports;
  }

 protected:
  NodeStatus tick() override {
    if (children_.size() != static_cast<std::size_t>(kCases) + 1) {
      throw BtError("Switch '" + name() + "' needs " + std::to_string(kCases + 1) +
                    " children (the cases and a default)");
    }
    int match = kCases;
    if (Result<std::string> variable = getInputAt<std::string>(0)) {
      for (int i = 0; i < kCases; ++i) {
        Result<std::string> value = getInputAt<std::string>(static_cast<std::size_t>(i) + 1);
        if (value && caseMatches(*variable, *value, enums())) {
          match = i;
          break;
        }
      }
    }
    if (running_ != -1 && running_ != match) haltChild(static_cast<std::size_t>(running_));
    const NodeStatus s = children_[static_cast<std::size_t>(match)]->executeTick();
    if (s == NodeStatus::kSkipped) {
      running_ = -1;
    } else if (s == NodeStatus::kRunning) {
      running_ = match;
    } else {
      resetChildren();
      running_ = -1;
    }
    return s;
  }
  void halt() override {
    running_ = -1;
    ControlNode::halt();
  }

 private:
  int running_ = -1;
};

}  // namespace

void builtin::registerControlNodes(Factory& f) {
  const NodeKind C = NodeKind::kControl;
  add<SequenceNode>(f, "Sequence", C, "Ticks children in order until one fails", false);
  add<SequenceNode>(f, "AsyncSequence", C, "Sequence that yields after each child", true);
  add<SequenceWithMemoryNode>(f, "SequenceWithMemory", C,
                              "Sequence that resumes at the failed child");
  add<ReactiveNode>(f, "ReactiveSequence", C, "Sequence that re-checks earlier children", true);
  add<FallbackNode>(f, "Fallback", C, "Ticks children in order until one succeeds");
  add<ReactiveNode>(f, "ReactiveFallback", C, "Fallback that re-checks earlier children", false);
  add<ParallelNode>(f, "Parallel", C, "Ticks all children; success/failure thresholds");
  add<ParallelAllNode>(f, "ParallelAll", C, "Ticks all children until all complete");
  add<IfThenElseNode>(f, "IfThenElse", C, "if child 1 then child 2 else child 3");
  add<WhileDoElseNode>(f, "WhileDoElse", C, "reactive if/then/else");
  add<SwitchNode<2>>(f, "Switch2", C, "Ticks the child of the matching case");
  add<SwitchNode<3>>(f, "Switch3", C, "Ticks the child of the matching case");
  add<SwitchNode<4>>(f, "Switch4", C, "Ticks the child of the matching case");
  add<SwitchNode<5>>(f, "Switch5", C, "Ticks the child of the matching case");
  add<SwitchNode<6>>(f, "Switch6", C, "Ticks the child of the matching case");
}

}  // namespace evb::bt
