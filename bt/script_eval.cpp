// The scripting language's evaluator: walks the syntax tree of script_ast.h against a blackboard,
// converting values as BehaviorTree.CPP does.
#include <cmath>
#include <cstdint>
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

double stringToDouble(const Any& value, Env& env) {
  const std::string& text = *value.stringPtr();
  if (text == "true") return 1.0;
  if (text == "false") return 0.0;
  if (env.enums != nullptr) {
    const auto it = env.enums->find(text);
    if (it != env.enums->end()) return static_cast<double>(it->second);
  }
  try {
    return detail::parseDouble(text);
  } catch (const BtError&) {
    runtimeError("'" + text + "' is not a number and can not be compared with one");
  }
}

// Stores `value` into an entry that already holds `dst`, converting like BehaviorTree.CPP's
// Any::copyInto: numbers keep the entry's type when no information is lost.
void storeInto(Any& dst, const Any& value, const std::string& key) {
  if (dst.empty()) {
    dst = value;
    return;
  }
  if (dst.kind() == value.kind()) {
    dst = value;
    return;
  }
  if (value.isString() && dst.isNumber()) {
    double number = 0.0;
    try {
      number = detail::parseDouble(*value.stringPtr());
    } catch (const BtError&) {
      runtimeError("can not assign '" + *value.stringPtr() + "' to the number entry '" + key + "'");
    }
    storeInto(dst, Any(number), key);
    return;
  }
  if (dst.isNumber() && value.isNumber()) {
    switch (dst.kind()) {
      case Any::Kind::kInt: {
        // As BehaviorTree.CPP's Any::copyInto, an integer entry stays an integer, and a value
        // that is not one is refused: never store a truncated or wrapped number (infinity cast
        // to an integer is undefined and gave -9223372036854775808).
        const double v = value.numberOrThrow();
        if (!std::isfinite(v)) {
          runtimeError("can not assign " + value.toString() + " to the integer entry '" + key +
                       "': the value is not a finite number (a division by zero?)");
        }
        // [-2^63, 2^63): the doubles that are int64_t values.
        constexpr double kLimit = 9223372036854775808.0;
        if (v < -kLimit || v >= kLimit) {
          runtimeError("can not assign " + value.toString() + " to the integer entry '" + key +
                       "': it is out of the range of a 64-bit integer");
        }
        if (std::floor(v) != v) {
          runtimeError("can not assign " + value.toString() + " to the integer entry '" + key +
                       "' without losing its fraction");
        }
        dst = Any(static_cast<std::int64_t>(v));
        return;
      }
      case Any::Kind::kDouble:
        dst = Any(value.numberOrThrow());
        return;
      case Any::Kind::kBool:
        dst = Any(value.cast<bool>());
        return;
      default:
        break;
    }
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
  switch (op) {
    case Op::kNeg:
      return Any(-v.numberOrThrow());
    case Op::kNot:
      return Any(v.cast<bool>() ? 0.0 : 1.0);
    case Op::kComplement:
      return Any(static_cast<double>(~v.cast<std::int64_t>()));
    default:
      runtimeError("bad unary operator");
  }
}

namespace {

Any applyBinary(Op op, const Any& l, const Any& r) {
  if (l.empty()) runtimeError(std::string("left operand of '") + opText(op) + "' is empty");
  if (r.empty()) runtimeError(std::string("right operand of '") + opText(op) + "' is empty");
  if (l.isNumber() && r.isNumber()) {
    const double a = l.numberOrThrow();
    const double b = r.numberOrThrow();
    switch (op) {
      case Op::kAdd:
        return Any(a + b);
      case Op::kSub:
        return Any(a - b);
      case Op::kMul:
        return Any(a * b);
      case Op::kDiv:
        return Any(a / b);
      case Op::kAnd:
        return Any((l.cast<bool>() && r.cast<bool>()) ? 1.0 : 0.0);
      case Op::kOr:
        return Any((l.cast<bool>() || r.cast<bool>()) ? 1.0 : 0.0);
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
      case Op::kConcat:
        return Any(l.toString() + r.toString());
      default:
        break;
    }
  }
  if ((op == Op::kConcat || op == Op::kAdd) && l.isString() && r.isString()) {
    return Any(*l.stringPtr() + *r.stringPtr());
  }
  if (op == Op::kConcat && (l.isString() || r.isString())) {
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
    int cmp = 0;
    if (l.isNumber() && r.isNumber()) {
      const double a = l.numberOrThrow(), b = r.numberOrThrow();
      cmp = a < b ? -1 : (a > b ? 1 : 0);
    } else if (l.isString() && r.isString()) {
      const int c = l.stringPtr()->compare(*r.stringPtr());
      cmp = c < 0 ? -1 : (c > 0 ? 1 : 0);
    } else if (l.isString() && r.isNumber()) {
      const double a = stringToDouble(l, env), b = r.numberOrThrow();
      cmp = a < b ? -1 : (a > b ? 1 : 0);
    } else if (l.isNumber() && r.isString()) {
      const double a = l.numberOrThrow(), b = stringToDouble(r, env);
      cmp = a < b ? -1 : (a > b ? 1 : 0);
    } else {
      runtimeError("can not compare " + l.typeName() + " with " + r.typeName());
    }
    bool ok = false;
    switch (ops[i]) {
      case Op::kEq:
        ok = cmp == 0;
        break;
      case Op::kNe:
        ok = cmp != 0;
        break;
      case Op::kLt:
        ok = cmp < 0;
        break;
      case Op::kLe:
        ok = cmp <= 0;
        break;
      case Op::kGt:
        ok = cmp > 0;
        break;
      case Op::kGe:
        ok = cmp >= 0;
        break;
      default:
        break;
    }
    if (!ok) return kFalse;
    l = std::move(r);
  }
  return kTrue;
}

Any Ternary::eval(Env& env) const {
  return cond->eval(env).cast<bool>() ? then_expr->eval(env) : else_expr->eval(env);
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
    if (value.isString() && dst.empty() && entry->parse != nullptr) {
      // A text into an entry typed by a port: convert it with that port's converter.
      Any converted;
      try {
        converted = Blackboard::convertForEntry(*entry, value);
      } catch (const BtError& e) {
        runtimeError("can not assign '" + *value.stringPtr() + "' to '" + key + "': " + e.what());
      }
      dst = std::move(converted);
      ++entry->sequence_id;
      return dst;
    }
    storeInto(dst, value, key);
  } else {
    if (dst.empty()) runtimeError("'" + key + "' is not set; it can not be updated");
    if (value.isNumber() && dst.isNumber()) {
      const double a = dst.numberOrThrow(), b = value.numberOrThrow();
      const double r = op == AssignOp::kAdd   ? a + b
                       : op == AssignOp::kSub ? a - b
                       : op == AssignOp::kMul ? a * b
                                              : a / b;
      storeInto(dst, Any(r), key);
    } else if (value.isString() && dst.isString() && op == AssignOp::kAdd) {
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

Any Script::evaluate(Blackboard& blackboard, const EnumTable* enums) const {
  if (!root_) throw BtError("script: evaluating an empty script");
  script_ast::Env env{blackboard, enums};
  return root_->eval(env);
}

}  // namespace evb::bt
