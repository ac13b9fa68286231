// The factory: registry of node types and of <BehaviorTree> definitions; builds Trees from
// BehaviorTree.CPP v4 XML.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "bt/blackboard.h"
#include "bt/node.h"
#include "bt/ports.h"
#include "bt/tree.h"

namespace evb::bt {

/// What the factory knows of a node type: for building, validating and TreeNodesModel.
struct NodeManifest {
  std::string id;
  NodeKind kind = NodeKind::kAction;
  PortsList ports;
  std::string description;
  bool builtin = false;
};

using NodeBuilder =
    std::function<std::unique_ptr<TreeNode>(const std::string& name, const NodeConfig& config)>;

namespace detail {
template <typename T, typename = void>
struct HasProvidedPorts : std::false_type {};
template <typename T>
struct HasProvidedPorts<T, std::void_t<decltype(T::providedPorts())>> : std::true_type {};
template <typename T>
NodeKind kindOf() {
  if constexpr (std::is_base_of_v<ControlNode, T>) {
    return NodeKind::kControl;
  } else if constexpr (std::is_base_of_v<DecoratorNode, T>) {
    return NodeKind::kDecorator;
  } else if constexpr (std::is_base_of_v<ConditionNode, T>) {
    return NodeKind::kCondition;
  } else {
    return NodeKind::kAction;
  }
}
}  // namespace detail

/// Registry of node types and tree definitions. A new Factory already knows the built-in nodes
/// (registerBuiltins). Building never crashes on a broken file: it throws BtError listing every
/// problem found (file, line, node, what is wrong).
class Factory {
 public:
  Factory();
  ~Factory();
  Factory(const Factory&) = delete;
  Factory& operator=(const Factory&) = delete;

  /// Registers T (constructor T(name, config, args...), optional static providedPorts()).
  template <typename T, typename... Args>
  void registerNodeType(const std::string& id, Args... args) {
    static_assert(std::is_base_of_v<TreeNode, T>, "T must derive from TreeNode");
    NodeManifest manifest;
    manifest.id = id;
    manifest.kind = detail::kindOf<T>();
    if constexpr (detail::HasProvidedPorts<T>::value) manifest.ports = T::providedPorts();
    registerBuilder(std::move(manifest),
                    [args...](const std::string& name, const NodeConfig& config) {
                      return std::unique_ptr<TreeNode>(new T(name, config, args...));
                    });
  }
  /// Registers a node type given its manifest and builder (replaces one with the same ID).
  void registerBuilder(NodeManifest manifest, NodeBuilder builder);
  void registerSimpleAction(const std::string& id, SimpleActionNode::Function function,
                            PortsList ports = {});
  void registerSimpleCondition(const std::string& id, SimpleConditionNode::Function function,
                               PortsList ports = {});
  /// Makes `name` usable in scripts and in enum-typed port literals.
  void registerScriptingEnum(std::string_view name, std::int64_t value);
  /// Marks every node type registered so far as built-in (TreeNodesModel may omit them).
  void markAllBuiltin();

  const NodeManifest* manifest(std::string_view id) const;
  /// Every registered node type, sorted by ID.
  std::vector<const NodeManifest*> manifests() const;

  /// Tree files (and the files they <include>) must be regular files of at most this size;
  /// anything else (a device such as /dev/zero, a FIFO, a directory, a huge file) is an error
  /// naming the file, instead of an endless or unbounded read.
  static constexpr std::size_t kMaxFileBytes = std::size_t{16} << 20;  // 16 MiB

  /// Registers every <BehaviorTree> of a file/text; returns its main_tree_to_execute (or "").
  std::string registerBehaviorTreeFromFile(const std::string& path);
  std::string registerBehaviorTreeFromText(const std::string& xml,
                                           const std::string& file_name = "<text>");
  std::vector<std::string> registeredBehaviorTrees() const;
  void clearRegisteredBehaviorTrees();

  /// Builds the registered tree `tree_id`. `blackboard` becomes the root blackboard (a new one
  /// if null).
  Tree createTree(const std::string& tree_id, Blackboard::Ptr blackboard = nullptr);
  /// Builds the main tree of a text/file (main_tree_to_execute, or its only <BehaviorTree>).
  /// Its definitions are used for this tree only and are not kept.
  Tree createTreeFromText(const std::string& xml, Blackboard::Ptr blackboard = nullptr,
                          const std::string& file_name = "<text>");
  Tree createTreeFromFile(const std::string& path, Blackboard::Ptr blackboard = nullptr);

  /// Checks a file without keeping anything: the diagnostics (empty when it is valid).
  std::vector<Diagnostic> validateFile(const std::string& path, std::string* summary = nullptr);
  std::vector<Diagnostic> validateText(const std::string& xml, const std::string& file_name,
                                       std::string* summary = nullptr);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// Registers the built-in nodes: controls (Sequence, SequenceWithMemory, ReactiveSequence,
/// AsyncSequence, Fallback, ReactiveFallback, Parallel, ParallelAll, IfThenElse, WhileDoElse,
/// Switch2..Switch6),
/// decorators (Inverter, ForceSuccess, ForceFailure, Repeat, RetryUntilSuccessful, Timeout,
/// Delay, KeepRunningUntilFailure, RunOnce, Precondition) and leaves (AlwaysSuccess,
/// AlwaysFailure, SetBlackboard, UnsetBlackboard, Script, ScriptCondition, Sleep). Factory() calls
/// it.
void registerBuiltins(Factory& factory);

}  // namespace evb::bt
