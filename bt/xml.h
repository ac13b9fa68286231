// Writing trees and node models as BehaviorTree.CPP v4 XML, and a text picture of a tree.
#pragma once

#include <string>

namespace evb::bt {

class Factory;
class Tree;

/// The tree as a v4 file: one <BehaviorTree> per subtree ID (SubTrees referenced, not
/// expanded), compact form, attributes as they were read. Reading it back gives the same tree.
std::string writeTreeToXml(const Tree& tree);

/// <root BTCPP_format="4"><TreeNodesModel>...</TreeNodesModel></root> of the registered node
/// types (without the built-in ones unless include_builtin), for editors such as Groot2.
std::string writeTreeNodesModelXml(const Factory& factory, bool include_builtin = true);

/// Indented text, one node a line: "Sequence 'name'  [port=value ...]"; with statuses if asked.
std::string printTree(const Tree& tree, bool with_status = false);

}  // namespace evb::bt
