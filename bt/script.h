// BehaviorTree.CPP's scripting language (the subset trees use): assignments, arithmetic,
// comparisons, logic, strings; used by Script, ScriptCondition, Precondition and _skipIf & co.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>

#include "bt/any.h"
#include "bt/blackboard.h"

namespace evb::bt {

/// Scripting enums: names usable in scripts and in enum-typed port literals.
using EnumTable =
    std::unordered_map<std::string, std::int64_t, detail::StringHash, std::equal_to<>>;

/// A parsed script: statements separated by ';' (optional, as in BehaviorTree.CPP). Supports
/// `:=` (create), `=` (assign existing), `+= -= *= /=`, `+ - * /`, `..` (concatenation),
/// `& | ^ ~`, `== != < <= > >=`, `&& || !`, `?:`, parentheses, numbers, 'strings' (or
/// "strings"), true/false, blackboard keys (also '@key' for the root blackboard) and scripting
/// enums. Values follow BehaviorTree.CPP 4.10: integer literals are integers; arithmetic,
/// negation, true/false and comparisons yield doubles. Parsing is done once; evaluating a
/// numeric script does not allocate.
class Script {
 public:
  /// Deepest nesting a script may have: each parenthesis, unary operator (- ! ~), branch of ?:
  /// and assignment opens one level. Deeper scripts are a parse error (naming the column), so
  /// hostile input can not overflow the stack of the parser or of the evaluator. A long chain
  /// of binary operators (1 + 1 + ... + 1) is not nesting and has no limit.
  static constexpr int kMaxNestingDepth = 256;

  Script() = default;
  /// Throws BtError naming the column and what was expected.
  static Script parse(std::string_view code);
  /// Value of the last statement; throws BtError on a runtime error (unknown key, bad types).
  Any evaluate(Blackboard& blackboard, const EnumTable* enums = nullptr) const;
  bool valid() const { return root_ != nullptr; }
  /// A script value as a condition (ScriptCondition, Precondition, _skipIf & co., && and ||),
  /// by BehaviorTree.CPP's rule: a double is true unless 0, an integer must be 0 or 1, a text
  /// is not a bool. Throws BtError for the others.
  static bool truth(const Any& value);
  const std::string& code() const { return code_; }

  struct Expr;

 private:
  std::shared_ptr<const Expr> root_;
  std::string code_;
};

}  // namespace evb::bt
