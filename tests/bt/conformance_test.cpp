// Conformance with BehaviorTree.CPP 4.10: each tree of tests/bt/conformance runs with the
// built-in nodes only, and its status and final root blackboard (or its error) must be the ones
// expectations.json gives, each worked out from BehaviorTree.CPP's code or tests ("source").
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>

#include "bt/error.h"
#include "bt/factory.h"
#include "bt/tree.h"

namespace evb::bt {
namespace {

const std::string kDir = std::string(EVB_SOURCE_ROOT) + "/tests/bt/conformance/";

nlohmann::json loadExpectations() {
  std::ifstream in(kDir + "expectations.json");
  std::stringstream text;
  text << in.rdbuf();
  return nlohmann::json::parse(text.str());
}

// "why not" if `actual` is not the expected value, "" if it is. A JSON integer expects an
// integer entry, a JSON float a double (within 1e-9), a string a string; {"double": "inf"}
// spells the non-finite doubles.
std::string mismatch(const Any& actual, const nlohmann::json& expected) {
  const std::string got = actual.typeName() + " " + actual.toString();
  if (expected.is_object()) {
    const std::string want = expected.at("double").get<std::string>();
    if (actual.kind() != Any::Kind::kDouble) return "expected the double " + want + ", got " + got;
    const double v = actual.cast<double>();
    const bool ok = want == "inf"    ? v == INFINITY
                    : want == "-inf" ? v == -INFINITY
                                     : (want == "nan" && std::isnan(v));
    return ok ? "" : "expected the double " + want + ", got " + got;
  }
  if (expected.is_number_integer()) {
    if (actual.kind() != Any::Kind::kInt ||
        actual.cast<std::int64_t>() != expected.get<std::int64_t>()) {
      return "expected the integer " + expected.dump() + ", got " + got;
    }
    return "";
  }
  if (expected.is_number_float()) {
    if (actual.kind() != Any::Kind::kDouble ||
        std::abs(actual.cast<double>() - expected.get<double>()) > 1e-9) {
      return "expected the double " + expected.dump() + ", got " + got;
    }
    return "";
  }
  if (actual.kind() != Any::Kind::kString || *actual.stringPtr() != expected.get<std::string>()) {
    return "expected the string " + expected.dump() + ", got " + got;
  }
  return "";
}

TEST(ConformanceTest, EveryTreeGivesBehaviorTreeCppsResult) {
  const nlohmann::json cases = loadExpectations();
  ASSERT_GE(cases.size(), 50u);
  for (const nlohmann::json& c : cases) {
    const std::string file = c.at("tree").get<std::string>();
    SCOPED_TRACE(file + " (" + c.at("source").get<std::string>() + ")");
    EXPECT_FALSE(c.at("source").get<std::string>().empty());
    Factory factory;
    std::string error;
    std::string when;
    std::optional<Tree> tree;
    NodeStatus status = NodeStatus::kIdle;
    try {
      when = "load";
      tree.emplace(factory.createTreeFromFile(kDir + file));
      when = "run";
      status = tree->runToCompletion(1000, 1000000).status;
    } catch (const std::exception& e) {
      error = e.what();
    }
    if (c.contains("error")) {
      EXPECT_FALSE(error.empty()) << "expected an error, the tree ended " << toString(status);
      EXPECT_EQ(when, c["error"].at("when").get<std::string>()) << error;
      EXPECT_NE(error.find(c["error"].at("contains").get<std::string>()), std::string::npos)
          << error;
      continue;
    }
    if (!error.empty()) {
      ADD_FAILURE() << "unexpected error at " << when << ": " << error;
      continue;
    }
    EXPECT_EQ(std::string(toString(status)), c.at("status").get<std::string>());
    const Blackboard::Ptr bb = tree->rootBlackboard();
    const nlohmann::json values = c.value("blackboard", nlohmann::json::object());
    for (const auto& [key, expected] : values.items()) {
      const Blackboard::Entry* entry = bb->getEntry(key);
      if (entry == nullptr || entry->value.empty()) {
        ADD_FAILURE() << "'" << key << "' is not on the root blackboard";
        continue;
      }
      const std::string why = mismatch(entry->value, expected);
      EXPECT_TRUE(why.empty()) << key << ": " << why;
    }
    const nlohmann::json absent = c.value("absent", nlohmann::json::array());
    for (const nlohmann::json& key : absent) {
      const Blackboard::Entry* entry = bb->getEntry(key.get<std::string>());
      EXPECT_TRUE(entry == nullptr || entry->value.empty())
          << key << " should not be on the root blackboard";
    }
  }
}

// Every built-in node we register appears in at least one conformance tree.
TEST(ConformanceTest, TheTreesUseEveryBuiltinNode) {
  std::string all;
  for (const nlohmann::json& c : loadExpectations()) {
    std::ifstream in(kDir + c.at("tree").get<std::string>());
    std::stringstream text;
    text << in.rdbuf();
    all += text.str();
  }
  Factory factory;
  for (const NodeManifest* m : factory.manifests()) {
    EXPECT_NE(all.find("<" + m->id + (m->id == "SubTree" ? " " : "")), std::string::npos)
        << m->id << " is in no conformance tree";
  }
}

}  // namespace
}  // namespace evb::bt
