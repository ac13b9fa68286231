// The built-in decorators (Inverter, Force*, Repeat, Retry, Timeout, Delay, RunOnce, Precondition,
// ...) and the SubTree node, with BehaviorTree.CPP 4.x semantics (halting, SKIPPED, tree clock).
#include <cstdint>
#include <string>

#include "bt/detail/builtin_nodes.h"
#include "bt/factory.h"
#include "bt/node.h"
#include "bt/script.h"

namespace evb::bt {

namespace {

using builtin::idleChild;
using builtin::isLiteralPort;
using builtin::msecToNs;
using builtin::requiredInput;

class InverterNode : public DecoratorNode {
 public:
  using DecoratorNode::DecoratorNode;

 protected:
  NodeStatus tick() override {
    setStatus(NodeStatus::kRunning);
    switch (const NodeStatus s = child_->executeTick()) {
      case NodeStatus::kSuccess:
        resetChild();
        return NodeStatus::kFailure;
      case NodeStatus::kFailure:
        resetChild();
        return NodeStatus::kSuccess;
      case NodeStatus::kRunning:
      case NodeStatus::kSkipped:
        return s;
      case NodeStatus::kIdle:
        idleChild(*this);
    }
    return status();
  }
};

class ForceNode : public DecoratorNode {
 public:
  ForceNode(const std::string& name, const NodeConfig& config, NodeStatus forced)
      : DecoratorNode(name, config), forced_(forced) {}

 protected:
  NodeStatus tick() override {
    setStatus(NodeStatus::kRunning);
    const NodeStatus s = child_->executeTick();
    if (isCompleted(s)) {
      resetChild();
      return forced_;
    }
    if (s == NodeStatus::kIdle) idleChild(*this);
    return s;
  }

 private:
  NodeStatus forced_;
};

class RepeatNode : public DecoratorNode {
 public:
  RepeatNode(const std::string& name, const NodeConfig& config)
      : DecoratorNode(name, config), literal_(isLiteralPort(*this, 0)) {
    if (literal_) cycles_ = requiredInput<int>(*this, 0);
  }
  static PortsList providedPorts() {
    return {InputPort<int>("num_cycles",
                           "Repeat a successful child up to N times. Use -1 to create an infinite "
                           "loop.")};
  }

 protected:
  NodeStatus tick() override {
    const int cycles = literal_ ? cycles_ : requiredInput<int>(*this, 0);
    bool loop = count_ < cycles || cycles == -1;
    setStatus(NodeStatus::kRunning);
    while (loop) {
      const NodeStatus previous = child_->status();
      switch (child_->executeTick()) {
        case NodeStatus::kSuccess:
          ++count_;
          loop = count_ < cycles || cycles == -1;
          resetChild();
          // Yield after a child that completed at once, so the loop stays interruptible.
          if (previous == NodeStatus::kIdle && loop) {
            emitWakeUpSignal();
            return NodeStatus::kRunning;
          }
          break;
        case NodeStatus::kFailure:
          count_ = 0;
          resetChild();
          return NodeStatus::kFailure;
        case NodeStatus::kRunning:
          return NodeStatus::kRunning;
        case NodeStatus::kSkipped:
          resetChild();
          return NodeStatus::kSkipped;
        case NodeStatus::kIdle:
          idleChild(*this);
      }
    }
    count_ = 0;
    return NodeStatus::kSuccess;
  }
  void halt() override {
    count_ = 0;
    DecoratorNode::halt();
  }

 private:
  int count_ = 0;
  bool literal_;
  int cycles_ = 0;
};

class RetryNode : public DecoratorNode {
 public:
  using DecoratorNode::DecoratorNode;
  static PortsList providedPorts() {
    return {InputPort<int>("num_attempts",
                           "Execute again a failing child up to N times. Use -1 to create an "
                           "infinite loop.")};
  }

 protected:
  NodeStatus tick() override {
    int attempts = requiredInput<int>(*this, 0);
    bool loop = count_ < attempts || attempts == -1;
    setStatus(NodeStatus::kRunning);
    while (loop) {
      const NodeStatus previous = child_->status();
      switch (child_->executeTick()) {
        case NodeStatus::kSuccess:
          count_ = 0;
          resetChild();
          return NodeStatus::kSuccess;
        case NodeStatus::kFailure: {
          ++count_;
          // The child may have changed the number of attempts.
          attempts = getInputAt<int>(0).value_or(attempts);
          loop = count_ < attempts || attempts == -1;
          resetChild();
          if (previous == NodeStatus::kIdle && loop) {
            emitWakeUpSignal();
            return NodeStatus::kRunning;
          }
          break;
        }
        case NodeStatus::kRunning:
          return NodeStatus::kRunning;
        case NodeStatus::kSkipped:
          resetChild();
          return NodeStatus::kSkipped;
        case NodeStatus::kIdle:
          idleChild(*this);
      }
    }
    count_ = 0;
    return NodeStatus::kFailure;
  }
  void halt() override {
    count_ = 0;
    DecoratorNode::halt();
  }

 private:
  int count_ = 0;
};

// Timeout: halts a child still RUNNING `msec` after the first tick (tree clock) and fails.
class TimeoutNode : public DecoratorNode {
 public:
  TimeoutNode(const std::string& name, const NodeConfig& config) : DecoratorNode(name, config) {
    context().timed_nodes.push_back(this);
  }
  static PortsList providedPorts() {
    return {InputPort<unsigned>("msec",
                                "After a certain amount of time, halt() the child if it is still "
                                "running.")};
  }
  std::int64_t pendingDeadlineNs() const override {
    return started_ && msec_ > 0 && child_->status() == NodeStatus::kRunning ? deadline_ns_ : -1;
  }

 protected:
  NodeStatus tick() override {
    msec_ = requiredInput<unsigned>(*this, 0);
    if (!started_) {
      started_ = true;
      setStatus(NodeStatus::kRunning);
      deadline_ns_ = nowNs() + msecToNs(msec_);
    } else if (msec_ > 0 && nowNs() >= deadline_ns_ && child_->status() == NodeStatus::kRunning) {
      resetChild();
      started_ = false;
      return NodeStatus::kFailure;
    }
    const NodeStatus s = child_->executeTick();
    if (isCompleted(s)) {
      started_ = false;
      resetChild();
    }
    return s;
  }
  void halt() override {
    started_ = false;
    DecoratorNode::halt();
  }

 private:
  bool started_ = false;
  unsigned msec_ = 0;
  std::int64_t deadline_ns_ = 0;
};

// Delay: RUNNING for `delay_msec` of tree time, then ticks the child.
class DelayNode : public DecoratorNode {
 public:
  DelayNode(const std::string& name, const NodeConfig& config) : DecoratorNode(name, config) {
    context().timed_nodes.push_back(this);
  }
  static PortsList providedPorts() {
    return {InputPort<unsigned>("delay_msec", "Tick the child after a few milliseconds")};
  }
  std::int64_t pendingDeadlineNs() const override {
    return started_ && nowNs() < deadline_ns_ ? deadline_ns_ : -1;
  }

 protected:
  NodeStatus tick() override {
    if (!started_) {
      const unsigned msec = requiredInput<unsigned>(*this, 0);
      started_ = true;
      setStatus(NodeStatus::kRunning);
      deadline_ns_ = nowNs() + msecToNs(msec);
      // The timer of a zero delay fires at once, which wakes the tree up.
      if (msec == 0) emitWakeUpSignal();
      return NodeStatus::kRunning;
    }
    if (nowNs() < deadline_ns_) return NodeStatus::kRunning;
    const NodeStatus s = child_->executeTick();
    if (isCompleted(s)) {
      started_ = false;
      resetChild();
    }
    return s;
  }
  void halt() override {
    started_ = false;
    DecoratorNode::halt();
  }

 private:
  bool started_ = false;
  std::int64_t deadline_ns_ = 0;
};

class KeepRunningUntilFailureNode : public DecoratorNode {
 public:
  using DecoratorNode::DecoratorNode;

 protected:
  NodeStatus tick() override {
    setStatus(NodeStatus::kRunning);
    switch (child_->executeTick()) {
      case NodeStatus::kFailure:
        resetChild();
        return NodeStatus::kFailure;
      case NodeStatus::kSuccess:
        resetChild();
        return NodeStatus::kRunning;
      case NodeStatus::kRunning:
        return NodeStatus::kRunning;
      default:
        break;
    }
    return status();
  }
};

class RunOnceNode : public DecoratorNode {
 public:
  using DecoratorNode::DecoratorNode;
  static PortsList providedPorts() {
    return {InputPort<bool>("then_skip", true,
                            "If true, skip after the first execution, otherwise return the same "
                            "NodeStatus returned once by the child.")};
  }

 protected:
  NodeStatus tick() override {
    const bool skip = getInputAt<bool>(0).value_or(true);
    if (done_) return skip ? NodeStatus::kSkipped : returned_;
    setStatus(NodeStatus::kRunning);
    const NodeStatus s = child_->executeTick();
    if (isCompleted(s)) {
      done_ = true;
      returned_ = s;
      resetChild();
    }
    return s;
  }

 private:
  bool done_ = false;
  NodeStatus returned_ = NodeStatus::kIdle;
};

class PreconditionNode : public DecoratorNode {
 public:
  PreconditionNode(const std::string& name, const NodeConfig& config)
      : DecoratorNode(name, config), script_(Script::parse(requiredInput<std::string>(*this, 0))) {}
  static PortsList providedPorts() {
    return {
        InputPort<std::string>("if"),
        InputPort<NodeStatus>("else", NodeStatus::kFailure, "Return status if condition is false")};
  }

 protected:
  NodeStatus tick() override {
    const NodeStatus otherwise = requiredInput<NodeStatus>(*this, 1);
    // The condition is checked only until the child starts running.
    if (!child_running_) {
      child_running_ = Script::truth(script_.evaluate(*config().blackboard, enums()));
    }
    if (!child_running_) return otherwise;
    const NodeStatus s = child_->executeTick();
    if (isCompleted(s)) {
      resetChild();
      child_running_ = false;
    }
    return s;
  }
  void halt() override {
    child_running_ = false;
    DecoratorNode::halt();
  }

 private:
  Script script_;
  bool child_running_ = false;
};

}  // namespace

// SubTree: the root of an included <BehaviorTree>, with its own blackboard.
class SubTreeNode : public DecoratorNode {
 public:
  using DecoratorNode::DecoratorNode;
  NodeKind kind() const override { return NodeKind::kSubTree; }
  static PortsList providedPorts() {
    return {InputPort<bool>("_autoremap", false,
                            "If true, all the ports with the same name will be remapped")};
  }

 protected:
  NodeStatus tick() override {
    if (status() == NodeStatus::kIdle) setStatus(NodeStatus::kRunning);
    const NodeStatus s = child_->executeTick();
    if (isCompleted(s)) resetChild();
    return s;
  }
};

void builtin::registerDecoratorNodes(Factory& f) {
  const NodeKind D = NodeKind::kDecorator;
  add<InverterNode>(f, "Inverter", D, "Swaps SUCCESS and FAILURE");
  add<ForceNode>(f, "ForceSuccess", D, "SUCCESS whatever the child answers", NodeStatus::kSuccess);
  add<ForceNode>(f, "ForceFailure", D, "FAILURE whatever the child answers", NodeStatus::kFailure);
  add<RepeatNode>(f, "Repeat", D, "Repeats a successful child");
  add<RetryNode>(f, "RetryUntilSuccessful", D, "Retries a failing child");
  add<TimeoutNode>(f, "Timeout", D, "Halts a child that runs too long (tree clock)");
  add<DelayNode>(f, "Delay", D, "Ticks the child after a delay (tree clock)");
  add<KeepRunningUntilFailureNode>(f, "KeepRunningUntilFailure", D,
                                   "RUNNING while the child succeeds");
  add<RunOnceNode>(f, "RunOnce", D, "Runs the child once");
  add<PreconditionNode>(f, "Precondition", D, "Ticks the child if a script is true");
  add<SubTreeNode>(f, "SubTree", NodeKind::kSubTree, "Includes another BehaviorTree");
}

}  // namespace evb::bt
