// Statuses, errors, conversions, Any and blackboards.
#include <cxxabi.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>

#include "bt/any.h"
#include "bt/blackboard.h"
#include "bt/convert.h"
#include "bt/error.h"
#include "bt/ports.h"
#include "bt/status.h"

namespace evb::bt {

std::string_view toString(NodeStatus status) {
  switch (status) {
    case NodeStatus::kIdle:
      return "IDLE";
    case NodeStatus::kRunning:
      return "RUNNING";
    case NodeStatus::kSuccess:
      return "SUCCESS";
    case NodeStatus::kFailure:
      return "FAILURE";
    case NodeStatus::kSkipped:
      return "SKIPPED";
  }
  return "UNKNOWN";
}

// ---------------------------------------------------------------- errors

std::string Diagnostic::toString() const {
  std::string out;
  if (!file.empty()) out += file;
  if (line > 0) out += (out.empty() ? "line " : ":") + std::to_string(line);
  if (!out.empty()) out += ": ";
  if (!node.empty()) out += "node " + node + ": ";
  out += message;
  return out;
}

namespace {
std::string joinDiagnostics(const std::vector<Diagnostic>& diagnostics) {
  std::string out;
  for (std::size_t i = 0; i < diagnostics.size(); ++i) {
    if (i > 0) out += '\n';
    out += diagnostics[i].toString();
  }
  return out;
}
}  // namespace

BtError::BtError(const std::string& message) : std::runtime_error(message) {
  Diagnostic d;
  d.message = message;
  diagnostics_.push_back(std::move(d));
}

BtError::BtError(std::vector<Diagnostic> diagnostics)
    : std::runtime_error(joinDiagnostics(diagnostics)), diagnostics_(std::move(diagnostics)) {}

// ---------------------------------------------------------------- conversions

namespace detail {

namespace {
std::string_view trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t' || text.front() == '\n' ||
                           text.front() == '\r')) {
    text.remove_prefix(1);
  }
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\n' ||
                           text.back() == '\r')) {
    text.remove_suffix(1);
  }
  return text;
}
[[noreturn]] void throwNotA(std::string_view text, std::string_view what) {
  throw BtError("'" + std::string(text) + "' is not " + std::string(what));
}
}  // namespace

bool parseBool(std::string_view text) {
  const std::string_view t = trim(text);
  if (t == "true" || t == "True" || t == "TRUE" || t == "1") return true;
  if (t == "false" || t == "False" || t == "FALSE" || t == "0") return false;
  throwNotA(text, "a bool (true/false)");
}

std::int64_t parseInt(std::string_view text) {
  const std::string_view t = trim(text);
  std::int64_t value = 0;
  const char* begin = t.data();
  if (!t.empty() && t.front() == '+') ++begin;
  const auto [end, ec] = std::from_chars(begin, t.data() + t.size(), value);
  if (t.empty() || ec != std::errc() || end != t.data() + t.size()) {
    if (ec == std::errc::result_out_of_range) throwOutOfRange(text, "integer");
    throwNotA(text, "an integer");
  }
  return value;
}

std::uint64_t parseUInt(std::string_view text) {
  const std::string_view t = trim(text);
  std::uint64_t value = 0;
  const char* begin = t.data();
  if (!t.empty() && t.front() == '+') ++begin;
  const auto [end, ec] = std::from_chars(begin, t.data() + t.size(), value);
  if (t.empty() || ec != std::errc() || end != t.data() + t.size()) {
    if (ec == std::errc::result_out_of_range) throwOutOfRange(text, "unsigned integer");
    throwNotA(text, "an unsigned integer");
  }
  return value;
}

double parseDouble(std::string_view text) {
  const std::string_view t = trim(text);
  double value = 0.0;
  const char* begin = t.data();
  if (!t.empty() && t.front() == '+') ++begin;
  const auto [end, ec] = std::from_chars(begin, t.data() + t.size(), value);
  if (t.empty() || ec != std::errc() || end != t.data() + t.size()) throwNotA(text, "a number");
  return value;
}

NodeStatus parseStatus(std::string_view text) {
  const std::string_view t = trim(text);
  if (t == "IDLE") return NodeStatus::kIdle;
  if (t == "RUNNING") return NodeStatus::kRunning;
  if (t == "SUCCESS") return NodeStatus::kSuccess;
  if (t == "FAILURE") return NodeStatus::kFailure;
  if (t == "SKIPPED") return NodeStatus::kSkipped;
  throwNotA(text, "a NodeStatus (IDLE, RUNNING, SUCCESS, FAILURE, SKIPPED)");
}

std::vector<std::string_view> splitList(std::string_view text) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = text.find(';', start);
    const std::string_view part = trim(
        text.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start));
    if (!part.empty()) parts.push_back(part);
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  return parts;
}

std::string formatDouble(double value) {
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  if (ec != std::errc()) return std::to_string(value);
  return std::string(buffer, end);
}

void throwOutOfRange(std::string_view text, std::string_view type) {
  throw BtError("'" + std::string(text) + "' is out of range for " + std::string(type));
}

std::string currentExceptionMessage() {
  try {
    throw;
  } catch (const std::exception& error) {
    return error.what();
  } catch (...) {
    return "unknown error";
  }
}

std::string demangledName(const std::type_info& type) {
  if (type == typeid(std::string)) return "std::string";
  if (type == typeid(int)) return "int";
  if (type == typeid(unsigned)) return "unsigned int";
  if (type == typeid(double)) return "double";
  if (type == typeid(bool)) return "bool";
  int status = 0;
  std::unique_ptr<char, void (*)(void*)> name(
      abi::__cxa_demangle(type.name(), nullptr, nullptr, &status), std::free);
  return status == 0 && name ? std::string(name.get()) : std::string(type.name());
}

}  // namespace detail

// ---------------------------------------------------------------- Any

std::type_index Any::type() const {
  switch (kind()) {
    case Kind::kEmpty:
      return typeid(void);
    case Kind::kBool:
      return typeid(bool);
    case Kind::kInt:
      return typeid(std::int64_t);
    case Kind::kDouble:
      return typeid(double);
    case Kind::kString:
      return typeid(std::string);
    case Kind::kOther:
      return std::get<std::any>(value_).type();
  }
  return typeid(void);
}

std::string Any::typeName() const {
  switch (kind()) {
    case Kind::kEmpty:
      return "empty";
    case Kind::kBool:
      return "bool";
    case Kind::kInt:
      return "integer";
    case Kind::kDouble:
      return "double";
    case Kind::kString:
      return "std::string";
    case Kind::kOther:
      return detail::demangledName(std::get<std::any>(value_).type());
  }
  return "?";
}

std::string Any::toString() const {
  switch (kind()) {
    case Kind::kEmpty:
      return "";
    case Kind::kBool:
      return std::get<bool>(value_) ? "1" : "0";
    case Kind::kInt:
      return std::to_string(std::get<std::int64_t>(value_));
    case Kind::kDouble:
      // std::to_string's fixed six decimals, what BehaviorTree.CPP's Any gives.
      return std::to_string(std::get<double>(value_));
    case Kind::kString:
      return std::get<std::string>(value_);
    case Kind::kOther:
      return "<" + typeName() + ">";
  }
  return "";
}

double Any::numberOrThrow() const {
  switch (kind()) {
    case Kind::kBool:
      return std::get<bool>(value_) ? 1.0 : 0.0;
    case Kind::kInt:
      return static_cast<double>(std::get<std::int64_t>(value_));
    case Kind::kDouble:
      return std::get<double>(value_);
    default:
      throwBadCast("a number");
  }
}

void Any::throwBadCast(std::string_view target) const {
  if (empty()) throw BtError("the value is empty (not set)");
  std::string text = kind() == Kind::kString ? "'" + toString() + "'" : toString();
  throw BtError("value " + text + " of type " + typeName() + " does not convert to " +
                std::string(target));
}

bool operator==(const Any& a, const Any& b) {
  if (a.isNumber() && b.isNumber()) return a.numberOrThrow() == b.numberOrThrow();
  if (a.kind() != b.kind()) return false;
  if (a.kind() == Any::Kind::kString) return *a.stringPtr() == *b.stringPtr();
  return a.kind() == Any::Kind::kEmpty;
}

// ---------------------------------------------------------------- ports

bool isBlackboardPointer(std::string_view text, std::string_view* key) {
  while (!text.empty() && text.front() == ' ') text.remove_prefix(1);
  while (!text.empty() && text.back() == ' ') text.remove_suffix(1);
  if (text.size() < 3 || text.front() != '{' || text.back() != '}') return false;
  if (key != nullptr) *key = text.substr(1, text.size() - 2);
  return true;
}

// ---------------------------------------------------------------- Blackboard

Blackboard::Ptr Blackboard::create(Ptr parent) { return Ptr(new Blackboard(std::move(parent))); }

Blackboard& Blackboard::root() {
  Blackboard* bb = this;
  while (bb->parent_ != nullptr) bb = bb->parent_.get();
  return *bb;
}

std::shared_ptr<Blackboard::Entry> Blackboard::findShared(std::string_view key) const {
  if (!key.empty() && key.front() == '@') {
    const Blackboard* bb = this;
    while (bb->parent_ != nullptr) bb = bb->parent_.get();
    return bb->findShared(key.substr(1));
  }
  const auto it = storage_.find(key);
  if (it != storage_.end()) return it->second.entry;
  if (parent_ != nullptr) {
    const auto remap = remapping_.find(key);
    if (remap != remapping_.end()) return parent_->findShared(remap->second);
    if (autoremap_ && !key.empty() && key.front() != '_') return parent_->findShared(key);
  }
  return nullptr;
}

std::shared_ptr<Blackboard::Entry> Blackboard::createShared(std::string_view key,
                                                            std::type_index type,
                                                            Any (*parse)(std::string_view)) {
  if (!key.empty() && key.front() == '@') return root().createShared(key.substr(1), type, parse);
  const auto it = storage_.find(key);
  if (it != storage_.end()) {
    Entry& entry = *it->second.entry;
    if (entry.declared_type == typeid(void)) {
      entry.declared_type = type;
      entry.parse = parse;
    }
    return it->second.entry;
  }
  Slot slot;
  const auto remap = remapping_.find(key);
  if (parent_ != nullptr && remap != remapping_.end()) {
    slot.entry = parent_->createShared(remap->second, type, parse);
  } else if (parent_ != nullptr && autoremap_ && !key.empty() && key.front() != '_') {
    slot.entry = parent_->createShared(key, type, parse);
  } else {
    slot.entry = std::make_shared<Entry>();
    slot.entry->declared_type = type;
    slot.entry->parse = parse;
    slot.local = true;
  }
  auto entry = slot.entry;
  storage_.emplace(std::string(key), std::move(slot));
  return entry;
}

Blackboard::Entry* Blackboard::getEntry(std::string_view key) { return findShared(key).get(); }
const Blackboard::Entry* Blackboard::getEntry(std::string_view key) const {
  return findShared(key).get();
}
Blackboard::Entry* Blackboard::createEntry(std::string_view key, std::type_index declared_type,
                                           Any (*parse)(std::string_view)) {
  return createShared(key, declared_type, parse).get();
}

Any Blackboard::convertForEntry(const Entry& entry, Any value) {
  if (!value.isString() || entry.parse == nullptr || entry.declared_type == typeid(std::string)) {
    return value;
  }
  return entry.parse(*value.stringPtr());
}

void Blackboard::set(std::string_view key, Any value) {
  Entry* entry = createEntry(key);
  entry->value = std::move(value);
  ++entry->sequence_id;
}

void Blackboard::unset(std::string_view key) {
  if (Entry* entry = getEntry(key)) {
    entry->value = Any();
    ++entry->sequence_id;
  }
}

void Blackboard::addSubtreeRemapping(std::string_view internal, std::string_view external) {
  remapping_.insert_or_assign(std::string(internal), std::string(external));
}

std::vector<std::string> Blackboard::keys() const {
  std::vector<std::string> out;
  for (const auto& [key, slot] : storage_) out.push_back(key);
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::string> Blackboard::localKeys() const {
  std::vector<std::string> out;
  for (const auto& [key, slot] : storage_) {
    if (slot.local) out.push_back(key);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace evb::bt
