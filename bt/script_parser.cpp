// The scripting language's front end: tokenizer and precedence-climbing parser, building the
// syntax tree of script_ast.h once per Script.
#include <cctype>
#include <charconv>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "bt/detail/script_ast.h"
#include "bt/error.h"
#include "bt/script.h"

namespace evb::bt {

namespace {

using script_ast::Assignment;
using script_ast::AssignOp;
using script_ast::Binary;
using script_ast::Comparison;
using script_ast::ExprPtr;
using script_ast::Literal;
using script_ast::Name;
using script_ast::Op;
using script_ast::Statements;
using script_ast::Ternary;
using script_ast::Unary;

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
      // As BehaviorTree.CPP, the ';' between statements is optional: "a := 1 b := 2" is two
      // statements, and so is 'it''s' (two strings, the script's value being 's').
      statements->list.push_back(parseStatement());
    }
    if (statements->list.empty()) fail(peek(), "the script is empty");
    if (statements->list.size() == 1) return statements->list.front();
    return statements;
  }

 private:
  [[noreturn]] void fail(const Token& token, const std::string& what) const {
    // Long scripts (hostile ones can be megabytes) are quoted by their beginning only.
    constexpr std::size_t kQuoted = 60;
    const std::string code = code_.size() <= kQuoted + 3
                                 ? std::string(code_)
                                 : std::string(code_.substr(0, kQuoted)) + "...";
    std::string found = token.type == Tok::kEnd ? "the end" : "'" + token.text + "'";
    if (found.size() > kQuoted) found = found.substr(0, kQuoted) + "...'";
    throw BtError("script '" + code + "': column " + std::to_string(token.column + 1) + ": " +
                  what + " (found " + found + ")");
  }

  // One more level of nesting (a parenthesis, a unary operator, a branch of ?: or an
  // assignment) for the scope of the guard: the recursion of the parser, and the depth of the
  // syntax tree that the evaluator recurses over, stay bounded by Script::kMaxNestingDepth.
  class Nesting {
   public:
    explicit Nesting(Parser& parser) : parser_(parser) {
      if (++parser_.depth_ > Script::kMaxNestingDepth) {
        parser_.fail(parser_.peek(), "the script nests more than " +
                                         std::to_string(Script::kMaxNestingDepth) +
                                         " levels (parentheses, unary operators, ?: and "
                                         "assignments each open one)");
      }
    }
    ~Nesting() { --parser_.depth_; }
    Nesting(const Nesting&) = delete;
    Nesting& operator=(const Nesting&) = delete;

   private:
    Parser& parser_;
  };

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
        const Nesting nesting(*this);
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
    const Nesting nesting(*this);
    t->then_expr = parseStatement();  // as BehaviorTree.CPP, `c ? x := 1 : 2` assigns
    if (peek().type != Tok::kColon) fail(peek(), "expected ':' of the ?: operator");
    ++pos_;
    t->else_expr = parseTernary();
    return t;
  }

  // Precedence levels, lowest first, as BehaviorTree.CPP's: || ; && ; comparisons ; | ^ ; & ;
  // + - .. ; * /  ('..' binds like '+', so 'a' .. 1 + 2 is ('a' .. 1) + 2, an error).
  struct BinOp {
    const char* text;
    Op op;
    int level;
  };
  static constexpr BinOp kBinOps[] = {
      {"||", Op::kOr, 0},    {"&&", Op::kAnd, 1}, {"|", Op::kBitOr, 3}, {"^", Op::kBitXor, 3},
      {"&", Op::kBitAnd, 4}, {"+", Op::kAdd, 5},  {"-", Op::kSub, 5},   {"..", Op::kConcat, 5},
      {"*", Op::kMul, 6},    {"/", Op::kDiv, 6},
  };
  static constexpr int kComparisonLevel = 2;
  static constexpr int kMaxLevel = 6;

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
    ExprPtr first = parseBinary(level + 1);
    if (currentBinOp(level) == nullptr) return first;
    // A chain of one precedence level is one node, evaluated left to right in a loop: a long
    // chain (1 + 1 + ... + 1) makes neither the evaluator nor the destructor recurse per term.
    auto chain = std::make_shared<Binary>();
    chain->operands.push_back(first);
    while (const BinOp* b = currentBinOp(level)) {
      ++pos_;
      chain->ops.push_back(b->op);
      chain->operands.push_back(parseBinary(level + 1));
    }
    return chain;
  }

  ExprPtr parseUnary() {
    if (isOp("-") || isOp("!") || isOp("~")) {
      const Op op = peek().text == "-" ? Op::kNeg : peek().text == "!" ? Op::kNot : Op::kComplement;
      const Nesting nesting(*this);
      ++pos_;
      ExprPtr operand = parseUnary();
      // Fold "-5" into a literal. Negation yields a double, as in BehaviorTree.CPP: "-1" is the
      // double -1.0, so an entry created by "q := -1" takes 2.5 later.
      if (op == Op::kNeg) {
        if (const auto* lit = dynamic_cast<const Literal*>(operand.get())) {
          if (lit->value.kind() == Any::Kind::kInt || lit->value.kind() == Any::Kind::kDouble) {
            return std::make_shared<Literal>(Any(-lit->value.numberOrThrow()));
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
        // BehaviorTree.CPP's scripts have no boolean type: true and false are 1.0 and 0.0.
        if (t.text == "true") return std::make_shared<Literal>(Any(1.0));
        if (t.text == "false") return std::make_shared<Literal>(Any(0.0));
        return std::make_shared<Name>(t.text);
      case Tok::kLParen: {
        const Nesting nesting(*this);
        ++pos_;
        ExprPtr e = parseStatement();  // an assignment too: (x := 2) * 3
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
  int depth_ = 0;  // levels of nesting open at pos_ (see Nesting)
};

}  // namespace

Script Script::parse(std::string_view code) {
  Script script;
  script.root_ = Parser(code).parseAll();
  script.code_ = std::string(code);
  return script;
}

}  // namespace evb::bt
