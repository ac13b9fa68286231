// Private to the factory (factory.cpp loads documents and keeps the registry, tree_builder.cpp
// builds trees): the parsed <BehaviorTree> definitions and Factory::Impl.
#pragma once

#include <tinyxml2.h>

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bt/blackboard.h"
#include "bt/error.h"
#include "bt/factory.h"
#include "bt/script.h"
#include "bt/tree.h"

namespace evb::bt {

namespace factory_impl {

struct TreeDefinition {
  std::string id;
  std::string file;
  std::shared_ptr<tinyxml2::XMLDocument> doc;
  const tinyxml2::XMLElement* element = nullptr;  // the <BehaviorTree>
};
using DefinitionMap = std::map<std::string, TreeDefinition, std::less<>>;

/// A port of a <SubTree ID="..."> declared in <TreeNodesModel>: without a default it must be
/// remapped by every use of the subtree (unless _autoremap), with one the default is used.
struct SubtreeModelPort {
  std::string name;
  bool has_default = false;
  std::string default_text;  // literal or "{key}"
};
using SubtreeModelMap = std::map<std::string, std::vector<SubtreeModelPort>, std::less<>>;

struct LoadedText {
  DefinitionMap definitions;
  SubtreeModelMap subtree_models;
  std::vector<std::string> order;  // IDs in file order
  std::string main_tree;
};

}  // namespace factory_impl

struct Factory::Impl {
  struct Registered {
    NodeManifest manifest;
    NodeBuilder builder;
  };
  std::map<std::string, Registered, std::less<>> nodes;
  factory_impl::DefinitionMap trees;
  factory_impl::SubtreeModelMap subtree_models;
  std::shared_ptr<EnumTable> enums = std::make_shared<EnumTable>();

  // Parses one v4 document; appends problems to `diagnostics`.
  void load(const std::string& text, const std::string& file, factory_impl::LoadedText& out,
            std::vector<Diagnostic>& diagnostics, int depth) const;
  Tree build(const factory_impl::DefinitionMap& definitions,
             const factory_impl::SubtreeModelMap& subtree_models, const std::string& main_id,
             Blackboard::Ptr blackboard) const;
};

}  // namespace evb::bt
