// The scripting language: values, precedence, assignment rules and error messages.
#include "bt/script.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>

#include "bt/error.h"
#include "tests/bt/child_process.h"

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

// As BehaviorTree.CPP 4.10: true/false and negation are doubles, so the entry they create takes
// any number later; integer literals stay integers.
TEST_F(ScriptTest, BooleansAndNegatedNumbersAreDoubles) {
  run("t := true; t = 5; q := -1; q = 2.5; i := 7");
  EXPECT_EQ(bb->getEntry("t")->value.kind(), Any::Kind::kDouble);
  EXPECT_DOUBLE_EQ(*bb->get<double>("t"), 5.0);
  EXPECT_DOUBLE_EQ(*bb->get<double>("q"), 2.5);
  EXPECT_EQ(bb->getEntry("i")->value.kind(), Any::Kind::kInt);
  EXPECT_EQ(run("false").kind(), Any::Kind::kDouble);
}

TEST_F(ScriptTest, NumbersInTextHaveSixDecimalsLikeStdToString) {
  EXPECT_EQ(run("'v' .. 1.5").cast<std::string>(), "v1.500000");
  EXPECT_EQ(run("'v' .. true").cast<std::string>(), "v1.000000");
  EXPECT_EQ(run("'n' .. 42").cast<std::string>(), "n42");
  bb->set("flag", true);  // a bool from C++ is 1 or 0, as BehaviorTree.CPP keeps it an integer
  EXPECT_EQ(run("'f' .. flag").cast<std::string>(), "f1");
  EXPECT_EQ(Any(13.0).cast<std::string>(), "13.000000");
}

TEST_F(ScriptTest, ConditionsAcceptDoublesAndTheIntegersZeroAndOneOnly) {
  EXPECT_TRUE(Script::truth(Any(0.5)));
  EXPECT_FALSE(Script::truth(Any(0.0)));
  EXPECT_TRUE(Script::truth(Any(1)));
  EXPECT_FALSE(Script::truth(Any(0)));
  EXPECT_TRUE(Script::truth(Any(true)));
  EXPECT_THROW(Script::truth(Any(3)), BtError);
  EXPECT_THROW(Script::truth(Any("true")), BtError);
  EXPECT_THROW(Script::truth(Any()), BtError);
  EXPECT_THROW(run("x := 3; x && true"), BtError);
  EXPECT_DOUBLE_EQ(run("!3").cast<double>(), 0.0);           // '!' takes any number
  EXPECT_EQ(run("3 ? 'a' : 'b'").cast<std::string>(), "a");  // and so does '?:'
}

TEST_F(ScriptTest, SemicolonsBetweenStatementsAreOptional) {
  EXPECT_DOUBLE_EQ(run("a := 1 b := a + 1 b").cast<double>(), 2.0);
  // A quote always ends a text: two statements, 'it' into x and then the text 's'.
  EXPECT_EQ(run("x := 'it''s'").cast<std::string>(), "s");
  EXPECT_EQ(bb->get<std::string>("x"), "it");
}

TEST_F(ScriptTest, AssignmentsInParenthesesAndInTheThenBranch) {
  EXPECT_DOUBLE_EQ(run("y := (x := 2) * 3").cast<double>(), 6.0);
  EXPECT_EQ(bb->get<int>("x"), 2);
  run("c := 1; c ? n := 5 : 0");
  EXPECT_EQ(bb->get<int>("n"), 5);
  EXPECT_THROW(Script::parse("c ? 1 : m := 2"), BtError);  // not in the else branch
}

TEST_F(ScriptTest, EqualityOfNumbersHasAFloatEpsilon) {
  EXPECT_DOUBLE_EQ(run("0.1 + 0.2 == 0.3").cast<double>(), 1.0);
  EXPECT_DOUBLE_EQ(run("1.00000001 != 1").cast<double>(), 0.0);
  EXPECT_DOUBLE_EQ(run("1.00000001 > 1").cast<double>(), 1.0);  // order stays exact
}

TEST_F(ScriptTest, TextIntoANumberEntryBecomesADouble) {
  run("n := 1; n = '7'");
  EXPECT_EQ(bb->getEntry("n")->value.kind(), Any::Kind::kDouble);
  EXPECT_DOUBLE_EQ(*bb->get<double>("n"), 7.0);
  EXPECT_THROW(run("n = 'seven'"), BtError);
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

std::string repeated(const std::string& piece, int times) {
  std::string out;
  for (int i = 0; i < times; ++i) out += piece;
  return out;
}

// The parse error of `code` (empty if it parses).
std::string parseError(const std::string& code) {
  try {
    Script::parse(code);
  } catch (const BtError& e) {
    return e.what();
  }
  return "";
}

// Hostile-input probe row 7: 5,000 nested '(' or 20,000 unary '-' overflowed the stack of the
// recursive-descent parser (SIGSEGV). They must be a parse error naming the limit and the column.
TEST_F(ScriptTest, DeepNestingIsAParseErrorNamingTheLimit) {
  const std::vector<std::string> hostile = {
      "x := " + repeated("(", 5000) + "1" + repeated(")", 5000),
      "x := " + repeated("-", 20000) + "1",
      "x := " + repeated("- ", 20000) + "x",
      repeated("!", 20000) + "true",
      repeated("~", 20000) + "1",
      repeated("true ? ", 5000) + "1" + repeated(" : 2", 5000),
      repeated("a := ", 5000) + "1",
      repeated("(1 + ", 5000) + "1" + repeated(")", 5000),
  };
  bool all_safe = true;
  for (const std::string& code : hostile) {
    const testing::ChildOutcome outcome = testing::runInChild([&code] {
      const std::string error = parseError(code);
      return error.find("256") != std::string::npos && error.find("column") != std::string::npos;
    });
    EXPECT_TRUE(outcome.exited && outcome.code == 0)
        << outcome.describe() << " for a script of " << code.size() << " characters starting "
        << code.substr(0, 12);
    all_safe = all_safe && outcome.exited;
  }
  ASSERT_TRUE(all_safe);
  // In this process now that it is known not to crash: the message is short and precise.
  const std::string error = parseError("x := " + repeated("(", 5000) + "1" + repeated(")", 5000));
  // "x := " opens the first level, the 256th '(' (column 261) the 257th.
  EXPECT_NE(error.find("column 261"), std::string::npos) << error;
  EXPECT_NE(error.find("more than 256 levels"), std::string::npos) << error;
  EXPECT_LT(error.size(), 400u) << error;  // the 10,000-character script is not echoed whole
}

TEST_F(ScriptTest, NestingUpToTheLimitStillWorks) {
  EXPECT_EQ(Script::kMaxNestingDepth, 256);
  // 255 parentheses inside an assignment: 256 levels.
  EXPECT_DOUBLE_EQ(run("x := " + repeated("(1 + ", 255) + "1" + repeated(")", 255)).cast<double>(),
                   256.0);
  EXPECT_DOUBLE_EQ(run(repeated("-", 256) + "3").cast<double>(), 3.0);
  EXPECT_FALSE(parseError(repeated("(", 257) + "1" + repeated(")", 257)).empty());
  // The deepest tree a script may have (every precedence level around each unary '-' and
  // parenthesis: 2 levels each; '..' binds like '+') still evaluates and is destroyed without
  // trouble.
  const std::string level = "1 || 1 && 1 == 1 | 1 & 1 + 1 * -(";
  const std::string deepest = repeated(level, 128) + "1" + repeated(")", 128);
  const testing::ChildOutcome outcome = testing::runInChild(
      [&deepest, this] { return Script::parse(deepest).evaluate(*bb).cast<bool>(); });
  EXPECT_TRUE(outcome.exited && outcome.code == 0) << outcome.describe();
}

// A long chain of one operator is not nesting: it is parsed and evaluated without recursing
// once per operand (200,000 terms used to overflow the stack when evaluated).
TEST_F(ScriptTest, LongOperatorChainsDoNotRecurse) {
  const std::string sum = "x := 1" + repeated(" + 1", 199999);
  const std::string concat = "s := 'a'" + repeated(" .. 'a'", 99999);
  const testing::ChildOutcome outcome = testing::runInChild(
      [&sum, &concat] {
        Blackboard::Ptr board = Blackboard::create();
        return Script::parse(sum).evaluate(*board).cast<double>() == 200000.0 &&
               Script::parse(concat).evaluate(*board).cast<std::string>().size() == 100000u;
      },
      ::evb::testing::kBuiltWithAddressSanitizer ? 300 : 20);  // 1 s here, 30 s under ASan
  ASSERT_TRUE(outcome.exited && outcome.code == 0) << outcome.describe();
  EXPECT_DOUBLE_EQ(run("10 - 2 - 3 * 2 / 4 + 1").cast<double>(), 7.5);  // still left-associative
  EXPECT_EQ(run("'' .. 1 .. 2 .. 'x'").cast<std::string>(), "12x");
  EXPECT_THROW(run("1 .. 2"), BtError);  // '..' needs a text on one side
}

// Hostile-input probe row 9: `a:=1; a:=a/0.0` stored -9223372036854775808 (infinity cast to an
// integer). A non-finite or out-of-range number never becomes an integer: it is an error.
TEST_F(ScriptTest, NonFiniteOrOutOfRangeNumbersNeverBecomeIntegers) {
  for (const char* code :
       {"a := 1; a := a / 0.0", "a := 1; a = -1 / 0", "a := 1; a /= 0", "a := 1; a = 0.0 / 0.0",
        "a := 1; a := 1e300", "a := 1; a *= 1e19", "a := 1; a = -9223372036854777856.0",
        "a := 1; a = 9223372036854775808.0"}) {
    bb = Blackboard::create();
    try {
      run(code);
      FAIL() << "expected an error for: " << code
             << ", a = " << bb->getEntry("a")->value.toString();
    } catch (const BtError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find("integer entry 'a'"), std::string::npos) << code << ": " << message;
    }
    EXPECT_EQ(bb->getEntry("a")->value.kind(), Any::Kind::kInt) << code;
    EXPECT_EQ(bb->get<std::int64_t>("a"), 1) << code;  // the entry kept its value
  }
  try {
    run("a := 1; a := a / 0.0");
  } catch (const BtError& e) {
    EXPECT_NE(std::string(e.what()).find("inf"), std::string::npos) << e.what();
  }
  // The extremes that are integers still are.
  bb = Blackboard::create();
  run("a := 1; a = -9223372036854775808.0");
  EXPECT_EQ(bb->get<std::int64_t>("a"), std::numeric_limits<std::int64_t>::min());
  EXPECT_THROW(run("a = 2 * 4611686018427387903"), BtError);  // 2^63 - 2 rounds to 2^63: too big
  EXPECT_EQ(bb->get<std::int64_t>("a"), std::numeric_limits<std::int64_t>::min());
  // A double entry takes infinity as it is.
  run("d := 1.5; d = d / 0");
  EXPECT_TRUE(std::isinf(*bb->get<double>("d")));
  // Conversions of values to integer types check the range the same way (no undefined casts).
  const double inf = std::numeric_limits<double>::infinity();
  for (const double v : {inf, -inf, std::nan(""), 1e19, -1e19, 9223372036854775808.0}) {
    EXPECT_THROW(Any(v).cast<std::int64_t>(), BtError) << v;
  }
  EXPECT_THROW(Any(18446744073709551616.0).cast<std::uint64_t>(), BtError);
  EXPECT_THROW(Any(-1.0).cast<unsigned>(), BtError);
  EXPECT_THROW(Any(3e9).cast<int>(), BtError);
  EXPECT_THROW(Any(128.0).cast<std::int8_t>(), BtError);
  EXPECT_EQ(Any(-128.0).cast<std::int8_t>(), -128);
  EXPECT_EQ(Any(4294967295.0).cast<std::uint32_t>(), 4294967295u);
  EXPECT_THROW(run("~(1 / 0)"), BtError);
  EXPECT_THROW(run("(1 / 0) & 1"), BtError);
}

TEST_F(ScriptTest, SeveralStatementsReturnTheLastValue) {
  EXPECT_EQ(run("x := 1; y := 2; x + y").cast<int>(), 3);
}

}  // namespace
}  // namespace evb::bt
