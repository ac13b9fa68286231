// String conversion of port values: built-in types, and the hook for our own types.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "bt/status.h"

namespace evb::bt {

/// Converter of one type from/to the text of an XML attribute. Specialise it for a type of your
/// own (kAvailable = true, static T fromString(std::string_view), static std::string
/// toString(const T&)); fromString throws BtError when the text does not convert.
template <typename T, typename Enable = void>
struct Convert {
  static constexpr bool kAvailable = false;
};

namespace detail {
bool parseBool(std::string_view text);
std::int64_t parseInt(std::string_view text);
std::uint64_t parseUInt(std::string_view text);
double parseDouble(std::string_view text);
NodeStatus parseStatus(std::string_view text);
std::vector<std::string_view> splitList(std::string_view text);  // "a;b;c"
std::string formatDouble(double value);
[[noreturn]] void throwOutOfRange(std::string_view text, std::string_view type);
}  // namespace detail

template <>
struct Convert<bool> {
  static constexpr bool kAvailable = true;
  static bool fromString(std::string_view text) { return detail::parseBool(text); }
  static std::string toString(bool value) { return value ? "true" : "false"; }
};

template <typename T>
struct Convert<T, std::enable_if_t<std::is_integral_v<T> && !std::is_same_v<T, bool>>> {
  static constexpr bool kAvailable = true;
  static T fromString(std::string_view text) {
    if constexpr (std::is_signed_v<T>) {
      const std::int64_t value = detail::parseInt(text);
      if (value < static_cast<std::int64_t>(std::numeric_limits<T>::min()) ||
          value > static_cast<std::int64_t>(std::numeric_limits<T>::max())) {
        detail::throwOutOfRange(text, "integer");
      }
      return static_cast<T>(value);
    } else {
      const std::uint64_t value = detail::parseUInt(text);
      if (value > static_cast<std::uint64_t>(std::numeric_limits<T>::max())) {
        detail::throwOutOfRange(text, "unsigned integer");
      }
      return static_cast<T>(value);
    }
  }
  static std::string toString(T value) { return std::to_string(value); }
};

template <typename T>
struct Convert<T, std::enable_if_t<std::is_floating_point_v<T>>> {
  static constexpr bool kAvailable = true;
  static T fromString(std::string_view text) { return static_cast<T>(detail::parseDouble(text)); }
  static std::string toString(T value) { return detail::formatDouble(value); }
};

template <>
struct Convert<std::string> {
  static constexpr bool kAvailable = true;
  static std::string fromString(std::string_view text) { return std::string(text); }
  static std::string toString(const std::string& value) { return value; }
};

template <>
struct Convert<NodeStatus> {
  static constexpr bool kAvailable = true;
  static NodeStatus fromString(std::string_view text) { return detail::parseStatus(text); }
  static std::string toString(NodeStatus value) { return std::string(evb::bt::toString(value)); }
};

/// Enums convert from their integer value (names registered as scripting enums are resolved by
/// the factory before this is called).
template <typename T>
struct Convert<T, std::enable_if_t<std::is_enum_v<T> && !std::is_same_v<T, NodeStatus>>> {
  static constexpr bool kAvailable = true;
  static T fromString(std::string_view text) { return static_cast<T>(detail::parseInt(text)); }
  static std::string toString(T value) { return std::to_string(static_cast<std::int64_t>(value)); }
};

/// "1;2;3" lists, as in BehaviorTree.CPP.
template <typename T>
struct Convert<std::vector<T>, std::enable_if_t<Convert<T>::kAvailable>> {
  static constexpr bool kAvailable = true;
  static std::vector<T> fromString(std::string_view text) {
    std::vector<T> out;
    for (std::string_view part : detail::splitList(text))
      out.push_back(Convert<T>::fromString(part));
    return out;
  }
  static std::string toString(const std::vector<T>& values) {
    std::string out;
    for (std::size_t i = 0; i < values.size(); ++i) {
      if (i > 0) out += ';';
      out += Convert<T>::toString(values[i]);
    }
    return out;
  }
};

/// Converts text to T with its Convert specialisation (compile error if there is none).
template <typename T>
T convertFromString(std::string_view text) {
  static_assert(Convert<T>::kAvailable, "no evb::bt::Convert<T> specialisation for this type");
  return Convert<T>::fromString(text);
}

}  // namespace evb::bt
