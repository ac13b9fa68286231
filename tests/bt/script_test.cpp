// The scripting language: values, precedence, assignment rules and error messages.
#include "bt/script.h"

#include <gtest/gtest.h>

#include "bt/error.h"

namespace evb::bt {
namespace {

class ScriptTest : public ::testing::Test {
 protected:
  Any run(const std::string& code) { return Script::parse(code).evaluate(*bb, &enums); }
  Blackboard::Ptr bb = Blackboard::create();
  EnumTable enums{{"RED", 1}, {"GREEN", 2}};
};

TEST_F(ScriptTest, ArithmeticPrecedenceAndDoubles) {
  EXPECT_DOUBLE_EQ(run("1 + 2 * 3").cast<double>(), 7.0);
  EXPECT_DOUBLE_EQ(run("(1 + 2) * 3").cast<double>(), 9.0);
  EXPECT_DOUBLE_EQ(run("10 / 4").cast<double>(), 2.5);
  EXPECT_DOUBLE_EQ(run("-3 + 1").cast<double>(), -2.0);
  EXPECT_DOUBLE_EQ(run("2 - 3 - 4").cast<double>(), -5.0);
  EXPECT_EQ(run("1 + 2").kind(), Any::Kind::kDouble);  // arithmetic yields doubles
  EXPECT_EQ(run("42").kind(), Any::Kind::kInt);        // integer literals stay integers
}

TEST_F(ScriptTest, ComparisonsLogicAndTernary) {
  EXPECT_TRUE(run("1 < 2").cast<bool>());
  EXPECT_FALSE(run("2 <= 1").cast<bool>());
  EXPECT_TRUE(run("1 < 2 < 3").cast<bool>());
  EXPECT_FALSE(run("3 > 2 > 2").cast<bool>());
  EXPECT_DOUBLE_EQ(run("true && false").cast<double>(), 0.0);
  EXPECT_DOUBLE_EQ(run("true || false").cast<double>(), 1.0);
  EXPECT_TRUE(run("!false").cast<bool>());
  EXPECT_TRUE(run("'abc' == 'abc'").cast<bool>());
  EXPECT_TRUE(run("'10' > 9").cast<bool>());  // a numeric string compares as a number
  bb->set("x", 3);
  EXPECT_EQ(run("x > 1 ? 'big' : 'small'").cast<std::string>(), "big");
  EXPECT_DOUBLE_EQ(run("5 & 3").cast<double>(), 1.0);
  EXPECT_DOUBLE_EQ(run("5 | 3").cast<double>(), 7.0);
}

TEST_F(ScriptTest, AssignmentsCreateUpdateAndKeepTheEntryType) {
  run("a := 1; b := 2.5; s := 'hi'");
  EXPECT_EQ(bb->getEntry("a")->value.kind(), Any::Kind::kInt);
  run("a += 2; b *= 2; s += ' there'");
  EXPECT_EQ(bb->get<int>("a"), 3);
  EXPECT_EQ(bb->getEntry("a")->value.kind(), Any::Kind::kInt);
  EXPECT_DOUBLE_EQ(*bb->get<double>("b"), 5.0);
  EXPECT_EQ(bb->get<std::string>("s"), "hi there");
  run("a = a * 2");
  EXPECT_EQ(bb->get<int>("a"), 6);
  EXPECT_THROW(run("a += 0.5"), BtError);  // an integer entry can not take a fraction
  EXPECT_EQ(run("c := 'x' .. 3").cast<std::string>(), "x3");
  EXPECT_EQ(bb->get<std::string>("c"), "x3");
}

TEST_F(ScriptTest, PlainAssignmentNeedsAnExistingEntry) {
  try {
    run("missing = 1");
    FAIL() << "expected an error";
  } catch (const BtError& e) {
    EXPECT_NE(std::string(e.what()).find(":="), std::string::npos) << e.what();
  }
  EXPECT_THROW(run("y + 1"), BtError);  // unknown variable
}

TEST_F(ScriptTest, EnumsAndRootKeys) {
  EXPECT_DOUBLE_EQ(run("c := GREEN; c").cast<double>(), 2.0);
  EXPECT_TRUE(run("c == 2").cast<bool>());
  Blackboard::Ptr child = Blackboard::create(bb);
  Script::parse("@g := 7").evaluate(*child, &enums);
  EXPECT_EQ(bb->get<int>("g"), 7);
  EXPECT_EQ(child->localKeys().size(), 0u);
}

TEST_F(ScriptTest, ParseErrorsNameTheColumn) {
  for (const char* bad : {"a := ", "1 +", "'open", "3 = 4", "(1 + 2", "a $ b", "",
                          "0xFFFFFFFFFFFFFFFFFFFF", "99999999999999999999", "2x"}) {
    try {
      Script::parse(bad);
      FAIL() << "expected a parse error for: " << bad;
    } catch (const BtError& e) {
      EXPECT_NE(std::string(e.what()).find("column"), std::string::npos) << e.what();
    }
  }
}

TEST_F(ScriptTest, SeveralStatementsReturnTheLastValue) {
  EXPECT_EQ(run("x := 1; y := 2; x + y").cast<int>(), 3);
}

}  // namespace
}  // namespace evb::bt
