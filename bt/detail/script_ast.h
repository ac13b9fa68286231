// Private to the scripting language: the syntax tree of a parsed Script, built by
// script_parser.cpp and evaluated by script_eval.cpp.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "bt/any.h"
#include "bt/blackboard.h"
#include "bt/script.h"

namespace evb::bt {

namespace script_ast {

struct Env {
  Blackboard& bb;
  const EnumTable* enums;
};

}  // namespace script_ast

struct Script::Expr {
  virtual ~Expr() = default;
  virtual Any eval(script_ast::Env& env) const = 0;
};

namespace script_ast {

using ExprPtr = std::shared_ptr<const Script::Expr>;

struct Literal : Script::Expr {
  Any value;
  explicit Literal(Any v) : value(std::move(v)) {}
  Any eval(Env& env) const override;
};

struct Name : Script::Expr {
  std::string name;
  explicit Name(std::string n) : name(std::move(n)) {}
  Any eval(Env& env) const override;
};

enum class Op {
  kNeg,
  kNot,
  kComplement,
  kAdd,
  kSub,
  kMul,
  kDiv,
  kConcat,
  kBitAnd,
  kBitOr,
  kBitXor,
  kAnd,
  kOr,
  kEq,
  kNe,
  kLt,
  kLe,
  kGt,
  kGe,
};

struct Unary : Script::Expr {
  Op op;
  ExprPtr operand;
  Unary(Op o, ExprPtr e) : op(o), operand(std::move(e)) {}
  Any eval(Env& env) const override;
};

// A left-associative chain of binary operators of one precedence level: ((a op0 b) op1 c) ...,
// flat so that a long chain is evaluated (and destroyed) without recursing per operand.
struct Binary : Script::Expr {
  std::vector<Op> ops;            // ops[i] combines the value so far with operands[i + 1]
  std::vector<ExprPtr> operands;  // ops.size() + 1 of them
  Any eval(Env& env) const override;
};

struct Comparison : Script::Expr {
  std::vector<Op> ops;
  std::vector<ExprPtr> operands;
  Any eval(Env& env) const override;
};

struct Ternary : Script::Expr {
  ExprPtr cond, then_expr, else_expr;
  Any eval(Env& env) const override;
};

enum class AssignOp { kCreate, kExisting, kAdd, kSub, kMul, kDiv };

struct Assignment : Script::Expr {
  AssignOp op;
  std::string key;
  ExprPtr rhs;
  Any eval(Env& env) const override;
};

struct Statements : Script::Expr {
  std::vector<ExprPtr> list;
  Any eval(Env& env) const override;
};

}  // namespace script_ast

}  // namespace evb::bt
