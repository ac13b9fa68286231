// Path-tracking JSON reading for the scenario, catalogue and robot loaders.
#include "sim/detail/json_reader.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace evb::sim::detail {

namespace {
std::string typeName(const nlohmann::json& v) { return v.type_name(); }
}  // namespace

nlohmann::json JsonNode::parseFile(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw ScenarioError(file, "", "cannot open the file");
  try {
    return nlohmann::json::parse(in, nullptr, true, false);
  } catch (const nlohmann::json::parse_error& e) {
    throw ScenarioError(file, "", std::string("invalid JSON: ") + e.what());
  }
}

void JsonNode::fail(const std::string& message) const {
  throw ScenarioError(file_, path_, message);
}

bool JsonNode::has(const std::string& key) const {
  return value_->is_object() && value_->contains(key);
}

JsonNode JsonNode::at(const std::string& key) const {
  if (!value_->is_object()) fail("expected an object, got " + typeName(*value_));
  auto it = value_->find(key);
  if (it == value_->end()) fail("missing field \"" + key + "\"");
  return JsonNode(*it, file_, path_ + "/" + key);
}

JsonNode JsonNode::at(std::size_t index) const {
  if (!value_->is_array()) fail("expected an array, got " + typeName(*value_));
  if (index >= value_->size()) fail("index " + std::to_string(index) + " out of range");
  return JsonNode((*value_)[index], file_, path_ + "/" + std::to_string(index));
}

std::size_t JsonNode::size() const {
  if (!value_->is_array()) fail("expected an array, got " + typeName(*value_));
  return value_->size();
}

void JsonNode::allowOnly(std::initializer_list<const char*> allowed) const {
  if (!value_->is_object()) fail("expected an object, got " + typeName(*value_));
  for (auto it = value_->begin(); it != value_->end(); ++it) {
    const std::string& key = it.key();
    if (key.rfind("comment", 0) == 0) continue;
    bool ok = std::any_of(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; });
    if (!ok) {
      std::ostringstream expected;
      for (const char* a : allowed) expected << (expected.tellp() > 0 ? ", " : "") << a;
      throw ScenarioError(
          file_, path_ + "/" + key,
          "unknown field \"" + key + "\" (expected one of: " + expected.str() + ")");
    }
  }
}

std::vector<std::string> JsonNode::keys() const {
  if (!value_->is_object()) fail("expected an object, got " + typeName(*value_));
  std::vector<std::string> out;
  for (auto it = value_->begin(); it != value_->end(); ++it) {
    if (it.key().rfind("comment", 0) == 0) continue;
    out.push_back(it.key());
  }
  return out;
}

double JsonNode::number() const {
  if (!value_->is_number()) fail("expected a number, got " + typeName(*value_));
  double v = value_->get<double>();
  if (!std::isfinite(v)) fail("expected a finite number");
  return v;
}

double JsonNode::positive() const {
  double v = number();
  if (!(v > 0.0)) fail("expected a positive number, got " + std::to_string(v));
  return v;
}

double JsonNode::nonNegative() const {
  double v = number();
  if (v < 0.0) fail("expected a non-negative number, got " + std::to_string(v));
  return v;
}

int JsonNode::integer() const {
  if (!value_->is_number_integer()) fail("expected an integer, got " + typeName(*value_));
  return value_->get<int>();
}

bool JsonNode::boolean() const {
  if (!value_->is_boolean()) fail("expected true or false, got " + typeName(*value_));
  return value_->get<bool>();
}

std::string JsonNode::string() const {
  if (!value_->is_string()) fail("expected a string, got " + typeName(*value_));
  return value_->get<std::string>();
}

std::vector<double> JsonNode::numbers() const {
  std::vector<double> out(size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = at(i).number();
  return out;
}

Eigen::Vector2d JsonNode::vec2() const {
  if (size() != 2) fail("expected an array of 2 numbers");
  return {at(std::size_t{0}).number(), at(std::size_t{1}).number()};
}

Eigen::Vector3d JsonNode::vec3() const {
  if (size() != 3) fail("expected an array of 3 numbers");
  return {at(std::size_t{0}).number(), at(std::size_t{1}).number(), at(std::size_t{2}).number()};
}

Rgb JsonNode::color() const {
  Eigen::Vector3d c = vec3();
  if (c.minCoeff() < 0.0 || c.maxCoeff() > 1.0) fail("expected colour components in [0, 1]");
  return Rgb{static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z())};
}

Pose2 JsonNode::pose2() const {
  allowOnly({"x", "y", "yaw_deg"});
  return Pose2{number("x"), number("y"), number("yaw_deg") * M_PI / 180.0};
}

PartClass JsonNode::partClass() const {
  std::string name = string();
  auto c = partClassFromString(name);
  if (!c) {
    fail("unknown part class \"" + name +
         "\" (expected cover_plate_a, cover_plate_b, battery_module or l_bracket)");
  }
  return *c;
}

}  // namespace evb::sim::detail
