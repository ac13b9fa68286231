// The built-in leaves: AlwaysSuccess/AlwaysFailure, Script, ScriptCondition, SetBlackboard,
// UnsetBlackboard and Sleep (tree clock).
#include <cstdint>
#include <string>
#include <utility>

#include "bt/blackboard.h"
#include "bt/detail/builtin_nodes.h"
#include "bt/factory.h"
#include "bt/node.h"
#include "bt/script.h"

namespace evb::bt {

namespace {

using builtin::msecToNs;
using builtin::requiredInput;

class AlwaysNode : public SyncActionNode {
 public:
  AlwaysNode(const std::string& name, const NodeConfig& config, NodeStatus answer)
      : SyncActionNode(name, config), answer_(answer) {}

 protected:
  NodeStatus tick() override { return answer_; }

 private:
  NodeStatus answer_;
};

class ScriptNode : public SyncActionNode {
 public:
  ScriptNode(const std::string& name, const NodeConfig& config)
      : SyncActionNode(name, config),
        script_(Script::parse(requiredInput<std::string>(*this, 0))) {}
  static PortsList providedPorts() {
    return {InputPort<std::string>("code", "Piece of code that can be parsed")};
  }

 protected:
  NodeStatus tick() override {
    script_.evaluate(*config().blackboard, enums());
    return NodeStatus::kSuccess;
  }

 private:
  Script script_;
};

class ScriptConditionNode : public ConditionNode {
 public:
  ScriptConditionNode(const std::string& name, const NodeConfig& config)
      : ConditionNode(name, config), script_(Script::parse(requiredInput<std::string>(*this, 0))) {}
  static PortsList providedPorts() {
    return {InputPort<std::string>("code",
                                   "Piece of code that can be parsed. Must return false or true")};
  }

 protected:
  NodeStatus tick() override {
    return Script::truth(script_.evaluate(*config().blackboard, enums())) ? NodeStatus::kSuccess
                                                                          : NodeStatus::kFailure;
  }

 private:
  Script script_;
};

class SetBlackboardNode : public SyncActionNode {
 public:
  using SyncActionNode::SyncActionNode;
  static PortsList providedPorts() {
    return {InputPort("value", "Value to be written into the output_key"),
            BidirectionalPort("output_key",
                              "Name of the blackboard entry where the value should be written")};
  }

 protected:
  NodeStatus tick() override {
    const std::string key = requiredInput<std::string>(*this, 1);
    const PortBinding& value = config().ports[0];
    Blackboard& bb = *config().blackboard;
    Any out;
    if (value.entry != nullptr) {
      out = value.entry->value;  // "{other_key}": copy that entry
    } else {
      out = Any(value.raw);
    }
    if (out.empty()) return NodeStatus::kFailure;
    Blackboard::Entry* dst = bb.createEntry(key);
    // A text written into a typed entry is converted to that entry's type.
    out = Blackboard::convertForEntry(*dst, std::move(out));
    if (out.isString() && !dst->value.empty() && dst->value.isNumber()) {
      Any converted;
      if (dst->value.kind() == Any::Kind::kInt) {
        converted = Any(detail::parseInt(*out.stringPtr()));
      } else if (dst->value.kind() == Any::Kind::kDouble) {
        converted = Any(detail::parseDouble(*out.stringPtr()));
      } else {
        converted = Any(detail::parseBool(*out.stringPtr()));
      }
      out = std::move(converted);
    }
    dst->value = std::move(out);
    ++dst->sequence_id;
    return NodeStatus::kSuccess;
  }
};

class UnsetBlackboardNode : public SyncActionNode {
 public:
  using SyncActionNode::SyncActionNode;
  static PortsList providedPorts() {
    return {InputPort<std::string>("key", "Key of the entry to remove")};
  }

 protected:
  NodeStatus tick() override {
    config().blackboard->unset(requiredInput<std::string>(*this, 0));
    return NodeStatus::kSuccess;
  }
};

class SleepNode : public StatefulActionNode {
 public:
  SleepNode(const std::string& name, const NodeConfig& config) : StatefulActionNode(name, config) {
    context().timed_nodes.push_back(this);
  }
  static PortsList providedPorts() { return {InputPort<unsigned>("msec")}; }
  std::int64_t pendingDeadlineNs() const override {
    return status() == NodeStatus::kRunning ? deadline_ns_ : -1;
  }

 protected:
  NodeStatus onStart() override {
    const unsigned msec = requiredInput<unsigned>(*this, 0);
    if (msec == 0) return NodeStatus::kSuccess;
    deadline_ns_ = nowNs() + msecToNs(msec);
    return NodeStatus::kRunning;
  }
  NodeStatus onRunning() override {
    return nowNs() >= deadline_ns_ ? NodeStatus::kSuccess : NodeStatus::kRunning;
  }
  void onHalted() override {}

 private:
  std::int64_t deadline_ns_ = 0;
};

}  // namespace

void builtin::registerLeafNodes(Factory& f) {
  const NodeKind A = NodeKind::kAction, Q = NodeKind::kCondition;
  add<AlwaysNode>(f, "AlwaysSuccess", A, "Returns SUCCESS", NodeStatus::kSuccess);
  add<AlwaysNode>(f, "AlwaysFailure", A, "Returns FAILURE", NodeStatus::kFailure);
  add<ScriptNode>(f, "Script", A, "Runs a script");
  add<ScriptConditionNode>(f, "ScriptCondition", Q, "SUCCESS if a script is true");
  add<SetBlackboardNode>(f, "SetBlackboard", A, "Writes a value into the blackboard");
  add<SleepNode>(f, "Sleep", A, "RUNNING for msec of tree time");
  add<UnsetBlackboardNode>(f, "UnsetBlackboard", A, "Clears a blackboard entry");
}

}  // namespace evb::bt
