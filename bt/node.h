// Tree nodes: the base class and the four families (control, decorator, action, condition).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "bt/any.h"
#include "bt/blackboard.h"
#include "bt/error.h"
#include "bt/ports.h"
#include "bt/script.h"
#include "bt/status.h"

namespace evb::bt {

class TreeNode;
class StatusObserver;

enum class NodeKind : std::uint8_t { kAction, kCondition, kControl, kDecorator, kSubTree };
std::string_view toString(NodeKind kind);  // "Action", "Condition", ...

/// State shared by every node of one tree: the injected clock, the wake-up flag, observers.
/// Owned by the Tree; nodes hold a pointer to it.
struct TreeContext {
  std::int64_t now_ns = 0;       // the tree's clock (simulated time), set by Tree::setTime
  std::uint64_t tick_count = 0;  // node ticks so far (every executeTick), for benchmarks
  bool wake_up = false;          // a node asked to be ticked again at once (see Tree::tickOnce)
  std::size_t observer_count = 0;
  std::vector<StatusObserver*> observers;
  std::vector<TreeNode*> timed_nodes;  // nodes with pendingDeadlineNs()
  const EnumTable* enums = nullptr;
};

/// Pre-conditions (_failureIf, _successIf, _skipIf, _while) and post-conditions (_onHalted,
/// _onFailure, _onSuccess, _post) of a node, parsed once at construction.
struct NodeConditions {
  enum Pre { kFailureIf = 0, kSuccessIf, kSkipIf, kWhileTrue, kPreCount };
  enum Post { kOnHalted = 0, kOnFailure, kOnSuccess, kAlways, kPostCount };
  static constexpr std::array<std::string_view, kPreCount> kPreNames = {"_failureIf", "_successIf",
                                                                        "_skipIf", "_while"};
  static constexpr std::array<std::string_view, kPostCount> kPostNames = {"_onHalted", "_onFailure",
                                                                          "_onSuccess", "_post"};
  std::array<Script, kPreCount> pre;
  std::array<Script, kPostCount> post;
};

/// A port of one node instance, resolved at construction: a converted literal or a blackboard
/// entry (already remapped), so reading it needs no string lookup.
struct PortBinding {
  PortInfo info;
  std::string raw;  // the XML text (or the default), empty if none
  bool is_set = false;
  std::string key;  // blackboard key when raw is "{key}"
  Blackboard::Entry* entry = nullptr;
  Any literal;  // converted literal otherwise
};

/// Everything a node receives at construction (BehaviorTree.CPP's NodeConfig).
struct NodeConfig {
  Blackboard::Ptr blackboard;
  std::vector<PortBinding> ports;
  std::uint16_t uid = 0;
  std::string path;             // "Sub::3/name" style path, unique in the tree
  std::string registration_id;  // "Sequence", "NavigateTo", ...
  TreeContext* context = nullptr;
  std::shared_ptr<const NodeConditions> conditions;  // nullptr when the node has none
  /// Attributes as written in XML (ports, conditions, remapping), for writing the tree back.
  std::vector<std::pair<std::string, std::string>> attributes;
};

/// Result of reading a port: a value or the reason there is none.
template <typename T>
class Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT(google-explicit-constructor)
  static Result failure(std::string error) {
    Result r;
    r.error_ = std::move(error);
    return r;
  }
  bool has_value() const { return value_.has_value(); }
  explicit operator bool() const { return value_.has_value(); }
  const T& value() const {
    if (!value_) throw BtError(error_);
    return *value_;
  }
  const T& operator*() const { return value(); }
  T value_or(T fallback) const { return value_ ? *value_ : std::move(fallback); }
  const std::string& error() const { return error_; }

 private:
  Result() = default;
  std::optional<T> value_;
  std::string error_;
};

/// Base of every node. executeTick() applies pre/post conditions and stores the status;
/// every status change reaches the tree's observers (one branch when there are none).
class TreeNode {
 public:
  TreeNode(std::string name, NodeConfig config);
  virtual ~TreeNode();
  TreeNode(const TreeNode&) = delete;
  TreeNode& operator=(const TreeNode&) = delete;

  /// Ticks the node: pre-conditions, tick(), post-conditions, status update.
  NodeStatus executeTick() {
    ++ctx_->tick_count;
    if (conditions_ != nullptr) [[unlikely]] {
      return executeTickWithConditions();
    }
    const NodeStatus status = tick();
    if (status != NodeStatus::kSkipped) setStatus(status);
    return status;
  }
  /// Halts the node (and its RUNNING descendants, deepest first), then runs _onHalted.
  void haltNode();
  /// Back to IDLE (notifies observers if it was not IDLE).
  void resetStatus() {
    if (status_ != NodeStatus::kIdle) {
      const NodeStatus previous = status_;
      status_ = NodeStatus::kIdle;
      if (ctx_->observer_count != 0) [[unlikely]] {
        notify(previous, NodeStatus::kIdle);
      }
    }
  }

  NodeStatus status() const { return status_; }
  const std::string& name() const { return cold_->name; }
  const std::string& registrationId() const { return cold_->config.registration_id; }
  const std::string& fullPath() const { return cold_->config.path; }
  std::uint16_t uid() const { return cold_->config.uid; }
  const NodeConfig& config() const { return cold_->config; }
  virtual NodeKind kind() const = 0;
  virtual std::size_t childrenCount() const { return 0; }
  virtual TreeNode* child(std::size_t /*index*/) const { return nullptr; }
  /// Tree time (ns) at which this node needs a tick (pending Delay/Timeout/Sleep), or -1.
  virtual std::int64_t pendingDeadlineNs() const { return -1; }

  /// Reads an input port converted to T (literal, default, or blackboard entry).
  template <typename T>
  Result<T> getInput(std::string_view port) const;
  template <typename T>
  bool getInput(std::string_view port, T& out) const {
    Result<T> r = getInput<T>(port);
    if (!r) return false;
    out = *r;
    return true;
  }
  /// Reads the port with the given index in providedPorts() order (no name lookup).
  template <typename T>
  Result<T> getInputAt(std::size_t index) const;
  /// Writes an output port; false (and nothing written) if it is not remapped to a key.
  template <typename T>
  bool setOutput(std::string_view port, T value);
  /// Index of a port in providedPorts() order, -1 if there is none.
  int portIndex(std::string_view port) const;

  /// Tree time in seconds / nanoseconds.
  double nowS() const { return static_cast<double>(ctx_->now_ns) * 1e-9; }
  std::int64_t nowNs() const { return ctx_->now_ns; }
  /// Ask the tree to tick again right away (used to make loops interruptible).
  void emitWakeUpSignal() { ctx_->wake_up = true; }
  bool requiresWakeUp() const { return true; }
  TreeContext& context() const { return *ctx_; }

 protected:
  virtual NodeStatus tick() = 0;
  /// Stop what the node does and go back to IDLE; called by haltNode() only when RUNNING or
  /// when a parent resets it.
  virtual void halt() = 0;
  void setStatus(NodeStatus status) {
    if (status == status_) return;
    const NodeStatus previous = status_;
    status_ = status;
    if (ctx_->observer_count != 0) [[unlikely]] {
      notify(previous, status);
    }
  }
  const EnumTable* enums() const { return ctx_->enums; }

 private:
  NodeStatus executeTickWithConditions();
  void notify(NodeStatus previous, NodeStatus status);
  std::string missingPortMessage(std::string_view port) const;
  std::string portErrorMessage(const PortBinding& port, std::string_view what) const;
  template <typename T>
  Result<T> readBinding(const PortBinding& port) const;

  // What a tick touches stays in the first bytes of the node; the rest lives apart.
  struct Cold {
    NodeConfig config;
    std::string name;
  };
  NodeStatus status_ = NodeStatus::kIdle;
  TreeContext* ctx_;
  const NodeConditions* conditions_;
  std::unique_ptr<Cold> cold_;
};

/// A node with children; halt() halts the RUNNING ones (in order) and resets all to IDLE.
class ControlNode : public TreeNode {
 public:
  using TreeNode::TreeNode;
  NodeKind kind() const override { return NodeKind::kControl; }
  void addChild(TreeNode* child) { children_.push_back(child); }
  std::size_t childrenCount() const override { return children_.size(); }
  TreeNode* child(std::size_t index) const override { return children_[index]; }

 protected:
  void halt() override {
    resetChildren();
    resetStatus();
  }
  void haltChild(std::size_t index) {
    TreeNode* c = children_[index];
    if (c->status() == NodeStatus::kRunning) c->haltNode();
    c->resetStatus();
  }
  void resetChildren() {
    for (std::size_t i = 0; i < children_.size(); ++i) haltChild(i);
  }
  std::vector<TreeNode*> children_;
};

/// A node with exactly one child.
class DecoratorNode : public TreeNode {
 public:
  using TreeNode::TreeNode;
  NodeKind kind() const override { return NodeKind::kDecorator; }
  void setChild(TreeNode* child) { child_ = child; }
  std::size_t childrenCount() const override { return child_ != nullptr ? 1 : 0; }
  TreeNode* child(std::size_t /*index*/) const override { return child_; }

 protected:
  void halt() override {
    resetChild();
    resetStatus();
  }
  void resetChild() {
    if (child_ == nullptr) return;
    if (child_->status() == NodeStatus::kRunning) child_->haltNode();
    child_->resetStatus();
  }
  TreeNode* child_ = nullptr;
};

/// An action that finishes within its tick (never returns RUNNING).
class SyncActionNode : public TreeNode {
 public:
  using TreeNode::TreeNode;
  NodeKind kind() const override { return NodeKind::kAction; }

 protected:
  void halt() final { resetStatus(); }
};

/// A condition: answers SUCCESS or FAILURE within its tick.
class ConditionNode : public TreeNode {
 public:
  using TreeNode::TreeNode;
  NodeKind kind() const override { return NodeKind::kCondition; }

 protected:
  void halt() final { resetStatus(); }
};

/// An action that takes several ticks: onStart() when ticked from IDLE, onRunning() while
/// RUNNING, onHalted() once when halted while RUNNING.
class StatefulActionNode : public TreeNode {
 public:
  using TreeNode::TreeNode;
  NodeKind kind() const override { return NodeKind::kAction; }
  /// True once halt() was requested, until the next onStart().
  bool isHaltRequested() const { return halt_requested_; }

 protected:
  virtual NodeStatus onStart() = 0;
  virtual NodeStatus onRunning() = 0;
  virtual void onHalted() = 0;
  NodeStatus tick() final;
  void halt() final;

 private:
  bool halt_requested_ = false;
};

/// Action/condition made of a function (Factory::registerSimpleAction/Condition).
class SimpleActionNode : public SyncActionNode {
 public:
  using Function = std::function<NodeStatus(TreeNode&)>;
  SimpleActionNode(const std::string& name, const NodeConfig& config, Function function)
      : SyncActionNode(name, config), function_(std::move(function)) {}

 protected:
  NodeStatus tick() override { return function_(*this); }

 private:
  Function function_;
};

class SimpleConditionNode : public ConditionNode {
 public:
  using Function = std::function<NodeStatus(TreeNode&)>;
  SimpleConditionNode(const std::string& name, const NodeConfig& config, Function function)
      : ConditionNode(name, config), function_(std::move(function)) {}

 protected:
  NodeStatus tick() override { return function_(*this); }

 private:
  Function function_;
};

// ---------------------------------------------------------------- port access

namespace detail {
bool lookupEnum(const EnumTable* enums, const Any& value, std::int64_t& out);
}

template <typename T>
Result<T> TreeNode::readBinding(const PortBinding& port) const {
  const Any* value = nullptr;
  if (port.entry != nullptr) {
    value = &port.entry->value;
    if (value->empty()) {
      return Result<T>::failure(portErrorMessage(port, "the blackboard entry is not set"));
    }
  } else if (port.is_set) {
    value = &port.literal;
  } else {
    return Result<T>::failure(portErrorMessage(port, "no value and no default"));
  }
  if constexpr (std::is_enum_v<T> && !std::is_same_v<T, NodeStatus>) {
    std::int64_t number = 0;
    if (detail::lookupEnum(ctx_->enums, *value, number)) return Result<T>(static_cast<T>(number));
  }
  try {
    return Result<T>(value->template cast<T>());
  } catch (const std::exception& error) {
    return Result<T>::failure(portErrorMessage(port, error.what()));
  }
}

template <typename T>
Result<T> TreeNode::getInputAt(std::size_t index) const {
  return readBinding<T>(cold_->config.ports[index]);
}

template <typename T>
Result<T> TreeNode::getInput(std::string_view port) const {
  const int index = portIndex(port);
  if (index < 0) return Result<T>::failure(missingPortMessage(port));
  return readBinding<T>(cold_->config.ports[static_cast<std::size_t>(index)]);
}

template <typename T>
bool TreeNode::setOutput(std::string_view port, T value) {
  const int index = portIndex(port);
  if (index < 0) return false;
  PortBinding& binding = cold_->config.ports[static_cast<std::size_t>(index)];
  if (binding.entry == nullptr) return false;
  binding.entry->value = Any(std::move(value));
  ++binding.entry->sequence_id;
  return true;
}

}  // namespace evb::bt
