// A tree as BehaviorTree.CPP names and writes it for Groot2: the full path of every node and the
// XML of WriteTreeToXML with `_uid` and `_fullpath`, shared by the log export and the live
// publisher so both show Groot2 the same tree.
#pragma once

#include <string>
#include <vector>

namespace evb::bt {
class Factory;
class Tree;
}  // namespace evb::bt

namespace evb::mission {

/// The full path BehaviorTree.CPP gives every node, by uid (index uid - 1):
/// "<subtree instance>/<name>", with "::<uid>" when the name is the node's ID.
std::vector<std::string> grootFullPaths(const bt::Tree& tree);

/// The tree as BehaviorTree.CPP's WriteTreeToXML(tree, true, true) writes it: one <BehaviorTree>
/// per subtree instance with its `_fullpath`, every node with its `_uid`, then the
/// <TreeNodesModel> of every node type of the factory.
std::string grootTreeXml(const bt::Tree& tree, const bt::Factory& factory);

}  // namespace evb::mission
