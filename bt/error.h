// The one exception type of the behaviour-tree engine.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace evb::bt {

/// Where a problem was found in a tree file; empty/zero fields are unknown.
struct Diagnostic {
  std::string file;
  int line = 0;
  std::string node;     // ID (and name) of the node, if any
  std::string message;  // what is wrong
  /// "file:line: node 'X': message".
  std::string toString() const;
};

/// Thrown for a broken tree file, a bad port value, a script error or a misuse of a node.
/// what() lists every diagnostic, one a line; diagnostics() gives them one by one.
class BtError : public std::runtime_error {
 public:
  explicit BtError(const std::string& message);
  explicit BtError(std::vector<Diagnostic> diagnostics);
  const std::vector<Diagnostic>& diagnostics() const { return diagnostics_; }

 private:
  std::vector<Diagnostic> diagnostics_;
};

}  // namespace evb::bt
