// Port declarations: what a node type reads and writes (its static providedPorts()).
#pragma once

#include <string>
#include <string_view>
#include <type_traits>
#include <typeindex>
#include <vector>

#include "bt/any.h"

namespace evb::bt {

enum class PortDirection : std::uint8_t { kInput, kOutput, kInOut };

/// Marker type of a port that accepts any value (no conversion at load time).
struct AnyTypeAllowed {};

namespace detail {
std::string demangledName(const std::type_info& type);
}

/// Name of a type as written in TreeNodesModel ("int", "double", "bool", "std::string", ...).
template <typename T>
std::string portTypeName() {
  if constexpr (std::is_same_v<T, std::string>) {
    return "std::string";
  } else if constexpr (std::is_same_v<T, AnyTypeAllowed>) {
    return "";
  } else if constexpr (std::is_same_v<T, NodeStatus>) {
    return "BT::NodeStatus";
  } else {
    return detail::demangledName(typeid(T));
  }
}

/// One declared port. `parse` converts a literal attribute to the port's type (nullptr when
/// the type has no string converter: then the value must come from the blackboard).
struct PortInfo {
  using Parser = Any (*)(std::string_view);

  std::string name;
  PortDirection direction = PortDirection::kInput;
  std::type_index type = typeid(void);
  std::string type_name;
  std::string description;
  bool has_default = false;
  std::string default_text;  // literal or "{key}"
  Parser parse = nullptr;
  bool is_enum = false;
};
using PortsList = std::vector<PortInfo>;

namespace detail {
template <typename T>
Any parseAs(std::string_view text) {
  if constexpr (std::is_same_v<T, std::string>) {
    return Any(std::string(text));
  } else {
    return Any(convertFromString<T>(text));
  }
}
template <typename T>
PortInfo makePort(PortDirection direction, std::string name, std::string description) {
  PortInfo info;
  info.name = std::move(name);
  info.direction = direction;
  info.description = std::move(description);
  if constexpr (!std::is_same_v<T, AnyTypeAllowed>) {
    info.type = typeid(T);
    if constexpr (Convert<T>::kAvailable) info.parse = &parseAs<T>;
  }
  info.type_name = portTypeName<T>();
  info.is_enum = std::is_enum_v<T> && !std::is_same_v<T, NodeStatus>;
  return info;
}
template <typename T, typename D>
void setDefault(PortInfo& info, const D& value) {
  info.has_default = true;
  if constexpr (std::is_convertible_v<D, std::string_view>) {
    info.default_text = std::string(std::string_view(value));
  } else {
    static_assert(Convert<T>::kAvailable, "a default value needs a Convert<T> specialisation");
    info.default_text = Convert<T>::toString(static_cast<T>(value));
  }
}
}  // namespace detail

template <typename T = AnyTypeAllowed>
PortInfo InputPort(std::string name, std::string description = {}) {
  return detail::makePort<T>(PortDirection::kInput, std::move(name), std::move(description));
}
/// Input port with a default value (a T, a literal text, or "{key}").
template <typename T, typename D>
PortInfo InputPort(std::string name, const D& default_value, std::string description) {
  PortInfo info =
      detail::makePort<T>(PortDirection::kInput, std::move(name), std::move(description));
  detail::setDefault<T>(info, default_value);
  return info;
}
template <typename T = AnyTypeAllowed>
PortInfo OutputPort(std::string name, std::string description = {}) {
  return detail::makePort<T>(PortDirection::kOutput, std::move(name), std::move(description));
}
template <typename T, typename D>
PortInfo OutputPort(std::string name, const D& default_value, std::string description) {
  PortInfo info =
      detail::makePort<T>(PortDirection::kOutput, std::move(name), std::move(description));
  detail::setDefault<T>(info, default_value);
  return info;
}
template <typename T = AnyTypeAllowed>
PortInfo BidirectionalPort(std::string name, std::string description = {}) {
  return detail::makePort<T>(PortDirection::kInOut, std::move(name), std::move(description));
}
template <typename T, typename D>
PortInfo BidirectionalPort(std::string name, const D& default_value, std::string description) {
  PortInfo info =
      detail::makePort<T>(PortDirection::kInOut, std::move(name), std::move(description));
  detail::setDefault<T>(info, default_value);
  return info;
}

/// True for "{key}" (spaces around allowed); *key receives "key".
bool isBlackboardPointer(std::string_view text, std::string_view* key = nullptr);

}  // namespace evb::bt
