// Test nodes that record their ticks and halts, for checking exact tick and halt order.
#pragma once

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "bt/factory.h"
#include "bt/node.h"

namespace evb::bt::testing {

/// The log the test nodes write ("A:tick", "A:halt", "W:start", ...).
struct Recorder {
  std::vector<std::string> log;
  std::vector<std::string> take() {
    std::vector<std::string> out;
    out.swap(log);
    return out;
  }
};

/// Leaf answering the statuses of its `answers` port in turn ("RUNNING;SUCCESS"), the last one
/// forever after; `answers="{key}"` reads one status from the blackboard at each tick.
class Scripted : public TreeNode {
 public:
  Scripted(const std::string& name, const NodeConfig& config, Recorder* recorder)
      : TreeNode(name, config), recorder_(recorder) {}
  static PortsList providedPorts() {
    return {InputPort<std::vector<NodeStatus>>("answers", "SUCCESS", "statuses to return in turn")};
  }
  NodeKind kind() const override { return NodeKind::kAction; }

 protected:
  NodeStatus tick() override {
    recorder_->log.push_back(name() + ":tick");
    const std::vector<NodeStatus> answers = getInputAt<std::vector<NodeStatus>>(0).value();
    const NodeStatus s = answers[std::min(index_, answers.size() - 1)];
    ++index_;
    return s;
  }
  void halt() override {
    recorder_->log.push_back(name() + ":halt");
    resetStatus();
  }

 private:
  Recorder* recorder_;
  std::size_t index_ = 0;
};

/// StatefulActionNode that runs `ticks` onRunning() calls then answers `result`.
class Worker : public StatefulActionNode {
 public:
  Worker(const std::string& name, const NodeConfig& config, Recorder* recorder)
      : StatefulActionNode(name, config), recorder_(recorder) {}
  static PortsList providedPorts() {
    return {InputPort<int>("ticks", 1, "RUNNING ticks"),
            InputPort<NodeStatus>("result", NodeStatus::kSuccess, "final answer")};
  }

 protected:
  NodeStatus onStart() override {
    recorder_->log.push_back(name() + ":start");
    left_ = getInputAt<int>(0).value();
    return left_ > 0 ? NodeStatus::kRunning : getInputAt<NodeStatus>(1).value();
  }
  NodeStatus onRunning() override {
    recorder_->log.push_back(name() + ":running");
    return --left_ > 0 ? NodeStatus::kRunning : getInputAt<NodeStatus>(1).value();
  }
  void onHalted() override { recorder_->log.push_back(name() + ":halted"); }

 private:
  Recorder* recorder_;
  int left_ = 0;
};

/// A factory with the built-ins plus Scripted (ID "Step") and Worker.
inline std::unique_ptr<Factory> makeFactory(Recorder& recorder) {
  auto factory = std::make_unique<Factory>();
  factory->registerNodeType<Scripted>("Step", &recorder);
  factory->registerNodeType<Worker>("Worker", &recorder);
  return factory;
}

/// Wraps a tree body into a v4 document with one BehaviorTree "Main".
inline std::string doc(const std::string& body) {
  return "<root BTCPP_format=\"4\"><BehaviorTree ID=\"Main\">" + body + "</BehaviorTree></root>";
}

}  // namespace evb::bt::testing
