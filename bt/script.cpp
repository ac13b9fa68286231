// The scripting language: tokenizer, precedence-climbing parser and tree-walking evaluator.
#include "bt/script.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <string>
#include <vector>

#include "bt/error.h"

namespace evb::bt {

namespace {

struct Env {
  Blackboard& bb;
  const EnumTable* enums;
};

}  // namespace

struct Script::Expr {
  virtual ~Expr() = default;
  virtual Any eval(Env& env) const = 0;
};

namespace {

using ExprPtr = std::shared_ptr<const Script::Expr>;

[[noreturn]] void runtimeError(const std::string& message) { throw BtError("script: " + message); }

const Any kTrue(1.0);
const Any kFalse(0.0);

struct Literal : Script::Expr {
  Any value;
  explicit Literal(Any v) : value(std::move(v)) {}
  Any eval(Env&) const override { return value; }
};

struct Name : Script::Expr {
  std::string name;
  explicit Name(std::string n) : name(std::move(n)) {}
  Any eval(Env& env) const override {
    if (env.enums != nullptr) {
      const auto it = env.enums->find(name);
      if (it != env.enums->end()) return Any(static_cast<double>(it->second));
    }
    const Blackboard::Entry* entry = env.bb.getEntry(name);
    if (entry == nullptr) runtimeError("variable not found: " + name);
    if (entry->value.empty()) runtimeError("variable '" + name + "' is not set");
    return entry->value;
  }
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

struct Unary : Script::Expr {
  Op op;
  ExprPtr operand;
  Unary(Op o, ExprPtr e) : op(o), operand(std::move(e)) {}
  Any eval(Env& env) const override {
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
};

struct Binary : Script::Expr {
  Op op;
  ExprPtr lhs, rhs;
  Binary(Op o, ExprPtr l, ExprPtr r) : op(o), lhs(std::move(l)), rhs(std::move(r)) {}
  Any eval(Env& env) const override {
    const Any l = lhs->eval(env);
    const Any r = rhs->eval(env);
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
};

struct Comparison : Script::Expr {
  std::vector<Op> ops;
  std::vector<ExprPtr> operands;
  Any eval(Env& env) const override {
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
};

struct Ternary : Script::Expr {
  ExprPtr cond, then_expr, else_expr;
  Any eval(Env& env) const override {
    return cond->eval(env).cast<bool>() ? then_expr->eval(env) : else_expr->eval(env);
  }
};

enum class AssignOp { kCreate, kExisting, kAdd, kSub, kMul, kDiv };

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
        const double v = value.numberOrThrow();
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

struct Assignment : Script::Expr {
  AssignOp op;
  std::string key;
  ExprPtr rhs;
  Any eval(Env& env) const override {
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
        runtimeError("this assignment operator can not be used between " + dst.typeName() +
                     " and " + value.typeName());
      }
    }
    ++entry->sequence_id;
    return dst;
  }
};

struct Statements : Script::Expr {
  std::vector<ExprPtr> list;
  Any eval(Env& env) const override {
    Any last;
    for (const ExprPtr& e : list) last = e->eval(env);
    return last;
  }
};

// ---------------------------------------------------------------- tokenizer

enum class Tok {
  kEnd,
  kNumber,
  kString,
  kName,
  kOp,
  kLParen,
  kRParen,
  kSemicolon,
  kQuestion,
  kColon
};

struct Token {
  Tok type = Tok::kEnd;
  std::string text;
  Any value;
  std::size_t column = 0;
};

class Parser {
 public:
  explicit Parser(std::string_view code) : code_(code) { tokenize(); }

  ExprPtr parseAll() {
    auto statements = std::make_shared<Statements>();
    while (peek().type != Tok::kEnd) {
      if (peek().type == Tok::kSemicolon) {
        ++pos_;
        continue;
      }
      statements->list.push_back(parseStatement());
      if (peek().type != Tok::kEnd && peek().type != Tok::kSemicolon) {
        fail(peek(), "expected ';' or the end of the script");
      }
    }
    if (statements->list.empty()) fail(peek(), "the script is empty");
    if (statements->list.size() == 1) return statements->list.front();
    return statements;
  }

 private:
  [[noreturn]] void fail(const Token& token, const std::string& what) const {
    std::string found = token.type == Tok::kEnd ? "the end" : "'" + token.text + "'";
    throw BtError("script '" + std::string(code_) + "': column " +
                  std::to_string(token.column + 1) + ": " + what + " (found " + found + ")");
  }

  void tokenize() {
    std::size_t i = 0;
    const std::size_t n = code_.size();
    while (i < n) {
      const char c = code_[i];
      if (std::isspace(static_cast<unsigned char>(c))) {
        ++i;
        continue;
      }
      Token t;
      t.column = i;
      if (std::isdigit(static_cast<unsigned char>(c)) ||
          (c == '.' && i + 1 < n && std::isdigit(static_cast<unsigned char>(code_[i + 1])))) {
        std::size_t j = i;
        bool real = false;
        if (c == '0' && j + 1 < n && (code_[j + 1] == 'x' || code_[j + 1] == 'X')) {
          j += 2;
          while (j < n && std::isxdigit(static_cast<unsigned char>(code_[j]))) ++j;
          t.text = std::string(code_.substr(i, j - i));
          std::int64_t hex = 0;
          const auto [end, ec] =
              std::from_chars(t.text.data() + 2, t.text.data() + t.text.size(), hex, 16);
          if (ec != std::errc() || end != t.text.data() + t.text.size())
            fail(t, "bad hexadecimal number");
          t.value = Any(hex);
        } else {
          while (j < n && std::isdigit(static_cast<unsigned char>(code_[j]))) ++j;
          if (j < n && code_[j] == '.' && !(j + 1 < n && code_[j + 1] == '.')) {
            real = true;
            ++j;
            while (j < n && std::isdigit(static_cast<unsigned char>(code_[j]))) ++j;
          }
          if (j < n && (code_[j] == 'e' || code_[j] == 'E')) {
            std::size_t k = j + 1;
            if (k < n && (code_[k] == '+' || code_[k] == '-')) ++k;
            if (k < n && std::isdigit(static_cast<unsigned char>(code_[k]))) {
              real = true;
              j = k;
              while (j < n && std::isdigit(static_cast<unsigned char>(code_[j]))) ++j;
            }
          }
          t.text = std::string(code_.substr(i, j - i));
          try {
            t.value = real ? Any(detail::parseDouble(t.text)) : Any(detail::parseInt(t.text));
          } catch (const BtError& e) {
            fail(t, e.what());
          }
        }
        if (j < n && (std::isalpha(static_cast<unsigned char>(code_[j])) || code_[j] == '_')) {
          Token bad;
          bad.column = j;
          bad.text = std::string(1, code_[j]);
          fail(bad, "a number can not be followed by a letter");
        }
        t.type = Tok::kNumber;
        i = j;
      } else if (c == '\'' || c == '"') {
        const std::size_t end = code_.find(c, i + 1);
        if (end == std::string_view::npos) {
          t.text = std::string(1, c);
          fail(t, "unterminated string literal");
        }
        t.type = Tok::kString;
        t.text = std::string(code_.substr(i, end - i + 1));
        t.value = Any(std::string(code_.substr(i + 1, end - i - 1)));
        i = end + 1;
      } else if (std::isalpha(static_cast<unsigned char>(c)) || c == '_' || c == '@') {
        std::size_t j = i + 1;
        while (j < n && (std::isalnum(static_cast<unsigned char>(code_[j])) || code_[j] == '_')) {
          ++j;
        }
        t.type = Tok::kName;
        t.text = std::string(code_.substr(i, j - i));
        i = j;
      } else if (c == '(') {
        t.type = Tok::kLParen, t.text = "(", ++i;
      } else if (c == ')') {
        t.type = Tok::kRParen, t.text = ")", ++i;
      } else if (c == ';') {
        t.type = Tok::kSemicolon, t.text = ";", ++i;
      } else if (c == '?') {
        t.type = Tok::kQuestion, t.text = "?", ++i;
      } else if (c == ':' && !(i + 1 < n && code_[i + 1] == '=')) {
        t.type = Tok::kColon, t.text = ":", ++i;
      } else {
        static const char* kOps[] = {
            ":=", "+=", "-=", "*=", "/=", "==", "!=", "<=", ">=", "&&", "||", "..",
            "=",  "+",  "-",  "*",  "/",  "<",  ">",  "!",  "~",  "&",  "|",  "^"};
        bool matched = false;
        for (const char* op : kOps) {
          const std::string_view o(op);
          if (code_.substr(i, o.size()) == o) {
            t.type = Tok::kOp;
            t.text = std::string(o);
            i += o.size();
            matched = true;
            break;
          }
        }
        if (!matched) {
          t.text = std::string(1, c);
          fail(t, "unexpected character");
        }
      }
      tokens_.push_back(std::move(t));
    }
    Token end;
    end.column = n;
    tokens_.push_back(end);
  }

  const Token& peek() const { return tokens_[pos_]; }
  bool isOp(std::string_view op) const { return peek().type == Tok::kOp && peek().text == op; }

  ExprPtr parseStatement() {
    if (peek().type == Tok::kName && tokens_[pos_ + 1].type == Tok::kOp) {
      const std::string& o = tokens_[pos_ + 1].text;
      AssignOp op;
      bool is_assign = true;
      if (o == ":=")
        op = AssignOp::kCreate;
      else if (o == "=")
        op = AssignOp::kExisting;
      else if (o == "+=")
        op = AssignOp::kAdd;
      else if (o == "-=")
        op = AssignOp::kSub;
      else if (o == "*=")
        op = AssignOp::kMul;
      else if (o == "/=")
        op = AssignOp::kDiv;
      else
        is_assign = false;
      if (is_assign) {
        auto a = std::make_shared<Assignment>();
        a->op = op;
        a->key = peek().text;
        if (a->key == "true" || a->key == "false") fail(peek(), "can not assign to a literal");
        pos_ += 2;
        a->rhs = parseStatement();
        return a;
      }
    }
    const ExprPtr e = parseTernary();
    const std::string& next = peek().text;
    const bool compound = next == "+=" || next == "-=" || next == "*=" || next == "/=";
    if (peek().type == Tok::kOp && (next == ":=" || next == "=" || compound)) {
      fail(peek(), "the left side of an assignment must be a blackboard key");
    }
    return e;
  }

  ExprPtr parseTernary() {
    ExprPtr cond = parseBinary(0);
    if (peek().type != Tok::kQuestion) return cond;
    ++pos_;
    auto t = std::make_shared<Ternary>();
    t->cond = cond;
    t->then_expr = parseTernary();
    if (peek().type != Tok::kColon) fail(peek(), "expected ':' of the ?: operator");
    ++pos_;
    t->else_expr = parseTernary();
    return t;
  }

  // Precedence levels, lowest first: || ; && ; comparisons ; .. ; | ^ ; & ; + - ; * /
  struct BinOp {
    const char* text;
    Op op;
    int level;
  };
  static constexpr BinOp kBinOps[] = {
      {"||", Op::kOr, 0},    {"&&", Op::kAnd, 1},   {"..", Op::kConcat, 3}, {"|", Op::kBitOr, 4},
      {"^", Op::kBitXor, 4}, {"&", Op::kBitAnd, 5}, {"+", Op::kAdd, 6},     {"-", Op::kSub, 6},
      {"*", Op::kMul, 7},    {"/", Op::kDiv, 7},
  };
  static constexpr int kComparisonLevel = 2;
  static constexpr int kMaxLevel = 7;

  const BinOp* currentBinOp(int level) const {
    if (peek().type != Tok::kOp) return nullptr;
    for (const BinOp& b : kBinOps) {
      if (b.level == level && peek().text == b.text) return &b;
    }
    return nullptr;
  }

  static bool comparisonOp(const std::string& text, Op& op) {
    if (text == "==")
      op = Op::kEq;
    else if (text == "!=")
      op = Op::kNe;
    else if (text == "<")
      op = Op::kLt;
    else if (text == "<=")
      op = Op::kLe;
    else if (text == ">")
      op = Op::kGt;
    else if (text == ">=")
      op = Op::kGe;
    else
      return false;
    return true;
  }

  ExprPtr parseBinary(int level) {
    if (level > kMaxLevel) return parseUnary();
    if (level == kComparisonLevel) {
      ExprPtr first = parseBinary(level + 1);
      Op op;
      if (peek().type != Tok::kOp || !comparisonOp(peek().text, op)) return first;
      auto c = std::make_shared<Comparison>();
      c->operands.push_back(first);
      while (peek().type == Tok::kOp && comparisonOp(peek().text, op)) {
        ++pos_;
        c->ops.push_back(op);
        c->operands.push_back(parseBinary(level + 1));
      }
      return c;
    }
    ExprPtr lhs = parseBinary(level + 1);
    while (const BinOp* b = currentBinOp(level)) {
      ++pos_;
      ExprPtr rhs = parseBinary(level + 1);
      lhs = std::make_shared<Binary>(b->op, lhs, rhs);
    }
    return lhs;
  }

  ExprPtr parseUnary() {
    if (isOp("-") || isOp("!") || isOp("~")) {
      const Op op = peek().text == "-" ? Op::kNeg : peek().text == "!" ? Op::kNot : Op::kComplement;
      ++pos_;
      ExprPtr operand = parseUnary();
      // Fold "-5" into a literal, keeping integers integers.
      if (op == Op::kNeg) {
        if (const auto* lit = dynamic_cast<const Literal*>(operand.get())) {
          if (lit->value.kind() == Any::Kind::kInt) {
            return std::make_shared<Literal>(Any(-lit->value.cast<std::int64_t>()));
          }
          if (lit->value.kind() == Any::Kind::kDouble) {
            return std::make_shared<Literal>(Any(-lit->value.cast<double>()));
          }
        }
      }
      return std::make_shared<Unary>(op, operand);
    }
    return parsePrimary();
  }

  ExprPtr parsePrimary() {
    const Token& t = peek();
    switch (t.type) {
      case Tok::kNumber:
      case Tok::kString:
        ++pos_;
        return std::make_shared<Literal>(t.value);
      case Tok::kName:
        ++pos_;
        if (t.text == "true") return std::make_shared<Literal>(Any(true));
        if (t.text == "false") return std::make_shared<Literal>(Any(false));
        return std::make_shared<Name>(t.text);
      case Tok::kLParen: {
        ++pos_;
        ExprPtr e = parseTernary();
        if (peek().type != Tok::kRParen) fail(peek(), "expected ')'");
        ++pos_;
        return e;
      }
      default:
        fail(t, "expected a value, a key or '('");
    }
  }

  std::string_view code_;
  std::vector<Token> tokens_;
  std::size_t pos_ = 0;
};

}  // namespace

Script Script::parse(std::string_view code) {
  Script script;
  script.root_ = Parser(code).parseAll();
  script.code_ = std::string(code);
  return script;
}

Any Script::evaluate(Blackboard& blackboard, const EnumTable* enums) const {
  if (!root_) throw BtError("script: evaluating an empty script");
  Env env{blackboard, enums};
  return root_->eval(env);
}

}  // namespace evb::bt
