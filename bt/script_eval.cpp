// The scripting language's evaluator: walks the syntax tree of script_ast.h against a blackboard,
// converting values as BehaviorTree.CPP does.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>

#include "bt/detail/script_ast.h"
#include "bt/error.h"
#include "bt/script.h"

namespace evb::bt {

namespace script_ast {

namespace {

[[noreturn]] void runtimeError(const std::string& message) { throw BtError("script: " + message); }

const Any kTrue(1.0);
const Any kFalse(0.0);

const char* opText(Op op) {
  switch (op) {
    case Op::kNeg:
      return "-";
    case Op::kNot:
      return "!";
    case Op::kComplement:
      return "~";
    case Op::kAdd:
      return "+";
    case Op::kSub:
      return "-";
    case Op::kMul:
      return "*";
    case Op::kDiv:
      return "/";
    case Op::kConcat:
      return "..";
    case Op::kBitAnd:
      return "&";
    case Op::kBitOr:
      return "|";
    case Op::kBitXor:
      return "^";
    case Op::kAnd:
      return "&&";
    case Op::kOr:
      return "||";
    case Op::kEq:
      return "==";
    case Op::kNe:
      return "!=";
    case Op::kLt:
      return "<";
    case Op::kLe:
      return "<=";
    case Op::kGt:
      return ">";
    case Op::kGe:
      return ">=";
  }
  return "?";
}

// A text used as a number, as BehaviorTree.CPP reads one: true/false, a scripting enum, or the
// number the text starts with ("10abc" is 10; "abc" is an error).
double stringToDouble(const Any& value, Env& env) {
  const std::string& text = *value.stringPtr();
  if (text == "true") return 1.0;
  if (text == "false") return 0.0;
  if (env.enums != nullptr) {
    const auto it = env.enums->find(text);
    if (it != env.enums->end()) return static_cast<double>(it->second);
  }
  double number = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), number);
  if (ec != std::errc()) runtimeError("'" + text + "' is not a number");
  return number;
}

// Equality of two numbers as BehaviorTree.CPP tests it: within a float's epsilon, so that
// 0.1 + 0.2 == 0.3 holds.
bool sameNumber(double a, double b) {
  return std::abs(a - b) <= static_cast<double>(std::numeric_limits<float>::epsilon());
}

// Stores the number `value` into an entry holding the number `dst`, keeping the entry's type
// (BehaviorTree.CPP's Any::copyInto): an integer entry only takes a whole number in its range,
// never a truncated or wrapped one (infinity cast to an integer is undefined behaviour).
void storeNumber(Any& dst, const Any& value, const std::string& key) {
  if (dst.kind() == Any::Kind::kDouble) {
    dst = Any(value.numberOrThrow());
    return;
  }
  if (value.kind() == Any::Kind::kInt) {
    // A bool entry (written by C++) given an integer other than 0 or 1 holds that integer, as
    // in BehaviorTree.CPP, which keeps bools as integers; reading it as a bool then fails.
    const std::int64_t v = value.cast<std::int64_t>();
    dst = dst.kind() == Any::Kind::kBool && (v == 0 || v == 1) ? Any(v == 1) : Any(v);
    return;
  }
  const double v = value.numberOrThrow();
  const char* what = dst.kind() == Any::Kind::kBool ? "bool" : "integer";
  if (!std::isfinite(v)) {
    runtimeError("can not assign " + value.toString() + " to the " + std::string(what) +
                 " entry '" + key + "': the value is not a finite number (a division by zero?)");
  }
  // [-2^63, 2^63): the doubles that are int64_t values.
  constexpr double kLimit = 9223372036854775808.0;
  if (v < -kLimit || v >= kLimit) {
    runtimeError("can not assign " + value.toString() + " to the " + std::string(what) +
                 " entry '" + key + "': it is out of the range of a 64-bit integer");
  }
  if (std::floor(v) != v) {
    runtimeError("can not assign " + value.toString() + " to the " + std::string(what) +
                 " entry '" + key + "' without losing its fraction");
  }
  storeNumber(dst, Any(static_cast<std::int64_t>(v)), key);
}

// `value` into the existing, non-empty value `dst` of entry `key`, as BehaviorTree.CPP's
// Any::copyInto: the same kind replaces it, a number converts to the entry's number type.
void storeInto(Any& dst, const Any& value, const std::string& key) {
  if (dst.empty() || dst.kind() == value.kind()) {
    dst = value;
    return;
  }
  if (dst.isNumber() && value.isNumber()) {
    storeNumber(dst, value, key);
    return;
  }
  runtimeError("can not assign a " + value.typeName() + " to the entry '" + key + "' holding a " +
               dst.typeName());
}

}  // namespace

Any Literal::eval(Env&) const { return value; }

Any Name::eval(Env& env) const {
  if (env.enums != nullptr) {
    const auto it = env.enums->find(name);
    if (it != env.enums->end()) return Any(static_cast<double>(it->second));
  }
  const Blackboard::Entry* entry = env.bb.getEntry(name);
  if (entry == nullptr) runtimeError("variable not found: " + name);
  if (entry->value.empty()) runtimeError("variable '" + name + "' is not set");
  return entry->value;
}

Any Unary::eval(Env& env) const {
  const Any v = operand->eval(env);
  if (v.empty()) runtimeError(std::string("operand of '") + opText(op) + "' is empty");
  if (!v.isNumber()) runtimeError(std::string("operator '") + opText(op) + "' needs a number");
  const double x = v.numberOrThrow();
  switch (op) {
    case Op::kNeg:
      return Any(-x);
    case Op::kNot:
      return Any(x != 0.0 ? 0.0 : 1.0);
    case Op::kComplement: {
      // As BehaviorTree.CPP: the number's integer part (2.5 is 2), if an int64_t holds it.
      constexpr double kLimit = 9223372036854775808.0;
      if (!(x >= -kLimit && x < kLimit)) runtimeError("number out of range for '~'");
      return Any(static_cast<double>(~static_cast<std::int64_t>(x)));
    }
    default:
      runtimeError("bad unary operator");
  }
}

namespace {

Any applyBinary(Op op, const Any& l, const Any& r) {
  if (l.empty()) runtimeError(std::string("left operand of '") + opText(op) + "' is empty");
  if (r.empty()) runtimeError(std::string("right operand of '") + opText(op) + "' is empty");
  if (l.isNumber() && r.isNumber()) {
    switch (op) {
      case Op::kAdd:
        return Any(l.numberOrThrow() + r.numberOrThrow());
      case Op::kSub:
        return Any(l.numberOrThrow() - r.numberOrThrow());
      case Op::kMul:
        return Any(l.numberOrThrow() * r.numberOrThrow());
      case Op::kDiv:
        return Any(l.numberOrThrow() / r.numberOrThrow());
      case Op::kAnd:
      case Op::kOr: {
        bool a = false, b = false;
        try {
          a = Script::truth(l);
          b = Script::truth(r);
        } catch (const BtError& e) {
          runtimeError(std::string("operator '") + opText(op) + "': " + e.what());
        }
        return Any((op == Op::kAnd ? (a && b) : (a || b)) ? 1.0 : 0.0);
      }
      case Op::kBitAnd:
      case Op::kBitOr:
      case Op::kBitXor: {
        std::int64_t x = 0, y = 0;
        if (!l.tryCast(x) || !r.tryCast(y)) {
          runtimeError("binary operators need integer operands");
        }
        const std::int64_t z = op == Op::kBitAnd ? (x & y) : op == Op::kBitOr ? (x | y) : (x ^ y);
        return Any(static_cast<double>(z));
      }
      default:
        break;  // '..' needs a string on one side
    }
  }
  if (op == Op::kAdd && l.isString() && r.isString()) {
    return Any(*l.stringPtr() + *r.stringPtr());
  }
  if (op == Op::kConcat && (l.isString() || r.isString()) && (l.isString() || l.isNumber()) &&
      (r.isString() || r.isNumber())) {
    return Any(l.toString() + r.toString());
  }
  runtimeError(std::string("operator '") + opText(op) + "' is not permitted between " +
               l.typeName() + " and " + r.typeName());
}

}  // namespace

Any Binary::eval(Env& env) const {
  Any value = operands[0]->eval(env);
  for (std::size_t i = 0; i < ops.size(); ++i) {
    const Any r = operands[i + 1]->eval(env);
    value = applyBinary(ops[i], value, r);
  }
  return value;
}

Any Comparison::eval(Env& env) const {
  Any l = operands[0]->eval(env);
  for (std::size_t i = 0; i < ops.size(); ++i) {
    Any r = operands[i + 1]->eval(env);
    if (l.empty() || r.empty()) {
      runtimeError(std::string("operand of '") + opText(ops[i]) + "' is empty");
    }
    bool ok = false;
    if (l.isString() && r.isString()) {
      const int c = l.stringPtr()->compare(*r.stringPtr());
      const Op o = ops[i];
      ok = o == Op::kEq   ? c == 0
           : o == Op::kNe ? c != 0
           : o == Op::kLt ? c < 0
           : o == Op::kLe ? c <= 0
           : o == Op::kGt ? c > 0
                          : c >= 0;
    } else {
      double a = 0.0, b = 0.0;
      if ((l.isNumber() || l.isString()) && (r.isNumber() || r.isString())) {
        a = l.isString() ? stringToDouble(l, env) : l.numberOrThrow();
        b = r.isString() ? stringToDouble(r, env) : r.numberOrThrow();
      } else {
        runtimeError("can not compare " + l.typeName() + " with " + r.typeName());
      }
      switch (ops[i]) {
        case Op::kEq:
          ok = sameNumber(a, b);
          break;
        case Op::kNe:
          ok = !sameNumber(a, b);
          break;
        case Op::kLt:
          ok = a < b;
          break;
        case Op::kLe:
          ok = a <= b;
          break;
        case Op::kGt:
          ok = a > b;
          break;
        case Op::kGe:
          ok = a >= b;
          break;
        default:
          break;
      }
    }
    if (!ok) return kFalse;
    l = std::move(r);
  }
  return kTrue;
}

Any Ternary::eval(Env& env) const {
  // As BehaviorTree.CPP: a number is true when not 0, a text is read as a number.
  const Any c = cond->eval(env);
  if (c.empty()) runtimeError("the condition of '?:' is empty");
  double x = 0.0;
  if (c.isString()) {
    x = stringToDouble(c, env);
  } else if (c.isNumber()) {
    x = c.numberOrThrow();
  } else {
    runtimeError("the condition of '?:' is a " + c.typeName() + ", not a number");
  }
  return x != 0.0 ? then_expr->eval(env) : else_expr->eval(env);
}

Any Assignment::eval(Env& env) const {
  Blackboard::Entry* entry = env.bb.getEntry(key);
  if (entry == nullptr) {
    if (op != AssignOp::kCreate) {
      runtimeError("the blackboard entry '" + key +
                   "' does not exist yet; use ':=' instead of '=' to create it");
    }
    entry = env.bb.createEntry(key);
  }
  const Any value = rhs->eval(env);
  if (value.empty()) runtimeError("the right side of the assignment to '" + key + "' is empty");
  Any& dst = entry->value;
  if (op == AssignOp::kCreate || op == AssignOp::kExisting) {
    const bool typed = entry->declared_type != typeid(void);
    if (dst.empty() && !typed) {
      dst = value;  // the first value of an untyped entry can be of any type
    } else if (value.isString() && !dst.isString()) {
      // A text into an entry of another type: the entry's port converter if it was declared
      // by a typed port, else a number entry takes the text's number (as a double).
      Any converted;
      if (typed && entry->parse != nullptr && entry->declared_type != typeid(std::string)) {
        try {
          converted = entry->parse(*value.stringPtr());
        } catch (const BtError& e) {
          runtimeError("can not assign '" + *value.stringPtr() + "' to '" + key + "': " + e.what());
        }
      } else if (dst.isNumber()) {
        converted = Any(stringToDouble(value, env));
      } else if (dst.empty()) {
        converted = value;
      } else {
        runtimeError("can not assign the text '" + *value.stringPtr() + "' to the entry '" + key +
                     "' holding a " + dst.typeName());
      }
      dst = std::move(converted);
    } else {
      storeInto(dst, value, key);
    }
  } else {
    if (dst.empty()) runtimeError("'" + key + "' is not set; it can not be updated");
    if (value.isNumber()) {
      if (!dst.isNumber()) {
        runtimeError("this assignment operator needs a number entry; '" + key + "' holds a " +
                     dst.typeName());
      }
      const double a = dst.numberOrThrow(), b = value.numberOrThrow();
      const double r = op == AssignOp::kAdd   ? a + b
                       : op == AssignOp::kSub ? a - b
                       : op == AssignOp::kMul ? a * b
                                              : a / b;
      storeNumber(dst, Any(r), key);
    } else if (value.isString() && op == AssignOp::kAdd && dst.isString()) {
      dst = Any(*dst.stringPtr() + *value.stringPtr());
    } else {
      runtimeError("this assignment operator can not be used between " + dst.typeName() + " and " +
                   value.typeName());
    }
  }
  ++entry->sequence_id;
  return dst;
}

Any Statements::eval(Env& env) const {
  Any last;
  for (const ExprPtr& e : list) last = e->eval(env);
  return last;
}

}  // namespace script_ast

bool Script::truth(const Any& value) {
  switch (value.kind()) {
    case Any::Kind::kDouble:
      return value.numberOrThrow() != 0.0;
    case Any::Kind::kBool:
      return value.cast<bool>();
    case Any::Kind::kInt: {
      const std::int64_t v = value.cast<std::int64_t>();
      if (v != 0 && v != 1) {
        throw BtError("script: the integer " + std::to_string(v) +
                      " is not a bool (only 0 and 1 are; implicit casting to bool is not allowed)");
      }
      return v == 1;
    }
    case Any::Kind::kEmpty:
      throw BtError("script: the value is empty, not a bool");
    default:
      throw BtError("script: a " + value.typeName() + " is not a bool (compare it instead, e.g. " +
                    "x == 'true')");
  }
}

Any Script::evaluate(Blackboard& blackboard, const EnumTable* enums) const {
  if (!root_) throw BtError("script: evaluating an empty script");
  script_ast::Env env{blackboard, enums};
  return root_->eval(env);
}

}  // namespace evb::bt
