// Private to the built-in nodes (control_nodes.cpp, decorator_nodes.cpp, leaf_nodes.cpp): the
// helpers they share and the registration function of each family, called by registerBuiltins.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>

#include "bt/error.h"
#include "bt/factory.h"
#include "bt/node.h"

namespace evb::bt::builtin {

[[noreturn]] inline void idleChild(const TreeNode& node) {
  throw BtError("node '" + node.name() + "' (" + node.registrationId() +
                "): a child returned IDLE");
}

template <typename T>
T requiredInput(const TreeNode& node, std::size_t index) {
  Result<T> r = node.getInputAt<T>(index);
  if (!r) throw BtError(r.error());
  return *r;
}

// A port given as a literal (or a literal default) never changes: read it once.
inline bool isLiteralPort(const TreeNode& node, std::size_t index) {
  return node.config().ports[index].entry == nullptr;
}

inline std::int64_t msecToNs(std::uint64_t msec) {
  return static_cast<std::int64_t>(msec) * 1000000;
}

template <typename T, typename... Args>
void add(Factory& factory, const std::string& id, NodeKind kind, std::string description,
         Args... args) {
  NodeManifest manifest;
  manifest.id = id;
  manifest.kind = kind;
  if constexpr (detail::HasProvidedPorts<T>::value) manifest.ports = T::providedPorts();
  manifest.description = std::move(description);
  factory.registerBuilder(std::move(manifest),
                          [args...](const std::string& name, const NodeConfig& config) {
                            return std::unique_ptr<TreeNode>(new T(name, config, args...));
                          });
}

// Sequence, Fallback, their reactive/memory variants, Parallel, IfThenElse, WhileDoElse, Switch.
void registerControlNodes(Factory& f);
// Inverter, Force*, Repeat, Retry, Timeout, Delay, KeepRunningUntilFailure, RunOnce,
// Precondition and SubTree.
void registerDecoratorNodes(Factory& f);
// AlwaysSuccess/Failure, Script, ScriptCondition, SetBlackboard, UnsetBlackboard, Sleep.
void registerLeafNodes(Factory& f);

}  // namespace evb::bt::builtin
