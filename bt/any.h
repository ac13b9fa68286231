// The value type of blackboard entries, port literals and script results.
#pragma once

#include <any>
#include <cstdint>
#include <string>
#include <string_view>
#include <type_traits>
#include <typeindex>
#include <utility>
#include <variant>

#include "bt/convert.h"

namespace evb::bt {

/// A dynamically typed value: empty, bool, 64-bit integer, double, string, or any other type.
/// Numbers convert between each other when no information is lost; strings convert to the
/// requested type with its Convert<T> specialisation. Numbers and bools never allocate.
class Any {
 public:
  enum class Kind : std::uint8_t { kEmpty, kBool, kInt, kDouble, kString, kOther };

  Any() = default;
  Any(bool value) : value_(value) {}  // NOLINT(google-explicit-constructor)
  template <typename T,
            std::enable_if_t<std::is_integral_v<T> && !std::is_same_v<T, bool>, int> = 0>
  Any(T value) : value_(static_cast<std::int64_t>(value)) {}  // NOLINT
  template <typename T, std::enable_if_t<std::is_enum_v<T>, int> = 0>
  Any(T value) : value_(static_cast<std::int64_t>(value)) {}   // NOLINT
  Any(double value) : value_(value) {}                         // NOLINT
  Any(float value) : value_(static_cast<double>(value)) {}     // NOLINT
  Any(std::string value) : value_(std::move(value)) {}         // NOLINT
  Any(const char* value) : value_(std::string(value)) {}       // NOLINT
  Any(std::string_view value) : value_(std::string(value)) {}  // NOLINT
  template <typename T, std::enable_if_t<!std::is_arithmetic_v<T> && !std::is_enum_v<T> &&
                                             !std::is_convertible_v<T, std::string_view> &&
                                             !std::is_same_v<std::decay_t<T>, Any>,
                                         int> = 0>
  Any(T value) : value_(std::any(std::move(value))) {}  // NOLINT

  Kind kind() const { return static_cast<Kind>(value_.index()); }
  bool empty() const { return kind() == Kind::kEmpty; }
  bool isNumber() const {
    return kind() == Kind::kInt || kind() == Kind::kDouble || kind() == Kind::kBool;
  }
  bool isString() const { return kind() == Kind::kString; }
  /// The C++ type held (void when empty).
  std::type_index type() const;
  /// Name of the held type for messages ("int", "double", "std::string", ...).
  std::string typeName() const;

  /// Converts to T; throws BtError saying why it does not convert.
  template <typename T>
  T cast() const;
  /// Like cast<T>, but returns false (and fills *error if given) instead of throwing.
  template <typename T>
  bool tryCast(T& out, std::string* error = nullptr) const;

  /// Text form, as BehaviorTree.CPP writes a value into a string: "42", "0.500000" (doubles
  /// with six decimals, "inf", "nan"), "1"/"0" for a bool, the string itself, or "<type>" for
  /// other types.
  std::string toString() const;

  const std::string* stringPtr() const { return std::get_if<std::string>(&value_); }
  double numberOrThrow() const;  // bool/int/double as double, else throws

  friend bool operator==(const Any& a, const Any& b);

 private:
  [[noreturn]] void throwBadCast(std::string_view target) const;
  template <typename T>
  T castNumber() const;

  std::variant<std::monostate, bool, std::int64_t, double, std::string, std::any> value_;
};

// ---------------------------------------------------------------- implementation

template <typename T>
T Any::castNumber() const {
  switch (kind()) {
    case Kind::kBool:
      return static_cast<T>(std::get<bool>(value_) ? 1 : 0);
    case Kind::kInt: {
      const std::int64_t v = std::get<std::int64_t>(value_);
      if constexpr (std::is_floating_point_v<T>) {
        return static_cast<T>(v);
      } else if constexpr (std::is_signed_v<T>) {
        if (v < static_cast<std::int64_t>(std::numeric_limits<T>::min()) ||
            v > static_cast<std::int64_t>(std::numeric_limits<T>::max())) {
          throwBadCast("a narrower integer (out of range)");
        }
        return static_cast<T>(v);
      } else {
        if (v < 0 || static_cast<std::uint64_t>(v) > std::numeric_limits<T>::max()) {
          throwBadCast("an unsigned integer (out of range)");
        }
        return static_cast<T>(v);
      }
    }
    case Kind::kDouble: {
      const double v = std::get<double>(value_);
      if constexpr (std::is_floating_point_v<T>) {
        return static_cast<T>(v);
      } else {
        // Casting a double outside T's range (or infinity, NaN) is undefined: check first.
        // T's range is [lo, hi) with hi = max + 1 = 2^digits, exact as a double.
        constexpr double hi = static_cast<double>(std::numeric_limits<T>::max() / 2 + 1) * 2.0;
        constexpr double lo = std::is_signed_v<T> ? -hi : 0.0;
        if (!(v >= lo && v < hi)) {
          throwBadCast(std::is_signed_v<T> ? "an integer (out of range or not finite)"
                                           : "an unsigned integer (out of range or not finite)");
        }
        const T t = static_cast<T>(v);
        if (static_cast<double>(t) != v) throwBadCast("an integer (the value has a fraction)");
        return t;
      }
    }
    case Kind::kString:
      return Convert<T>::fromString(std::get<std::string>(value_));
    default:
      throwBadCast("a number");
  }
}

template <typename T>
T Any::cast() const {
  using U = std::decay_t<T>;
  if constexpr (std::is_same_v<U, Any>) {
    return *this;
  } else if constexpr (std::is_same_v<U, bool>) {
    switch (kind()) {
      case Kind::kBool:
        return std::get<bool>(value_);
      case Kind::kInt: {
        // As BehaviorTree.CPP: only 0 and 1 are bools, 3 is not "true".
        const std::int64_t v = std::get<std::int64_t>(value_);
        if (v != 0 && v != 1) throwBadCast("bool (only the integers 0 and 1 are bools)");
        return v == 1;
      }
      case Kind::kDouble:
        return std::get<double>(value_) != 0.0;
      case Kind::kString:
        return Convert<bool>::fromString(std::get<std::string>(value_));
      default:
        throwBadCast("bool");
    }
  } else if constexpr (std::is_arithmetic_v<U>) {
    return castNumber<U>();
  } else if constexpr (std::is_enum_v<U>) {
    if (kind() == Kind::kString) return Convert<U>::fromString(std::get<std::string>(value_));
    if (kind() == Kind::kOther) {
      if (const U* p = std::any_cast<U>(&std::get<std::any>(value_))) return *p;
    }
    return static_cast<U>(castNumber<std::int64_t>());
  } else if constexpr (std::is_same_v<U, std::string>) {
    if (kind() == Kind::kString) return std::get<std::string>(value_);
    if (kind() == Kind::kEmpty || kind() == Kind::kOther) throwBadCast("std::string");
    return toString();
  } else {
    if (kind() == Kind::kOther) {
      if (const U* p = std::any_cast<U>(&std::get<std::any>(value_))) return *p;
    }
    if constexpr (Convert<U>::kAvailable) {
      if (kind() == Kind::kString) return Convert<U>::fromString(std::get<std::string>(value_));
    }
    throwBadCast("the requested type");
  }
}

namespace detail {
std::string currentExceptionMessage();
}

template <typename T>
bool Any::tryCast(T& out, std::string* error) const {
  try {
    out = cast<T>();
    return true;
  } catch (...) {
    if (error != nullptr) *error = detail::currentExceptionMessage();
    return false;
  }
}

}  // namespace evb::bt
