// Tree building: turns a parsed <BehaviorTree> definition into the nodes of a Tree (ports,
// pre/post conditions, SubTree blackboards), reporting every problem in one pass.
#include <tinyxml2.h>

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "bt/detail/factory_impl.h"
#include "bt/error.h"
#include "bt/factory.h"
#include "bt/script.h"

namespace evb::bt {

namespace {

using factory_impl::DefinitionMap;
using factory_impl::SubtreeModelMap;
using factory_impl::TreeDefinition;

bool isConditionAttribute(std::string_view name, int& pre, int& post) {
  pre = post = -1;
  for (int i = 0; i < NodeConditions::kPreCount; ++i) {
    if (NodeConditions::kPreNames[static_cast<std::size_t>(i)] == name) pre = i;
  }
  for (int i = 0; i < NodeConditions::kPostCount; ++i) {
    if (NodeConditions::kPostNames[static_cast<std::size_t>(i)] == name) post = i;
  }
  return pre >= 0 || post >= 0;
}

bool isIgnoredAttribute(std::string_view name) {
  return name == "_description" || name == "_uid" || name == "_fullpath";
}

// The value of a literal SubTree port, typed as BehaviorTree.CPP 4.10 types it: a whole text
// integer ("42", "-7") is an integer, a whole number otherwise ("3.14", "1e3", "inf") a double,
// anything else ("1;2;3", "+5", "0x10", "") a string; so scripts inside can do arithmetic on it.
Any subtreeLiteral(const std::string& text) {
  if (text.empty()) return Any(text);
  const char* begin = text.data();
  const char* end = begin + text.size();
  if (text.find_first_of(".eE") == std::string::npos) {
    std::int64_t integer = 0;
    const auto [ptr, ec] = std::from_chars(begin, end, integer);
    if (ec == std::errc() && ptr == end) return Any(integer);
  }
  double number = 0.0;
  const auto [ptr, ec] = std::from_chars(begin, end, number);
  if (ec == std::errc() && ptr == end) return Any(number);
  return Any(text);
}

// Builds one tree: nodes in depth-first order, every problem recorded (building goes on with
// the siblings of a broken node, so one pass reports every error).
class Builder {
 public:
  Builder(const Factory::Impl& impl, const DefinitionMap& definitions,
          const SubtreeModelMap& models, Tree& tree)
      : impl_(impl), definitions_(definitions), models_(models), tree_(tree) {}

  std::vector<Diagnostic> diagnostics;

  void buildMain(const std::string& id, Blackboard::Ptr blackboard) {
    const auto it = definitions_.find(id);
    if (it == definitions_.end()) {
      diagnostics.push_back({"", 0, "", "no BehaviorTree with ID '" + id + "'"});
      return;
    }
    SubtreeInstance main;
    main.tree_id = id;
    main.blackboard = blackboard;
    tree_.mutableSubtrees().push_back(main);
    stack_.push_back(id);
    const std::size_t before = tree_.nodes().size();
    buildNode(it->second.element->FirstChildElement(), it->second, blackboard, "", nullptr);
    if (tree_.nodes().size() > before) {
      tree_.mutableSubtrees()[0].root = tree_.nodes()[before].get();
    }
    stack_.pop_back();
  }

 private:
  void error(const TreeDefinition& def, const tinyxml2::XMLElement* el, const std::string& node,
             const std::string& message) {
    diagnostics.push_back({def.file, el != nullptr ? el->GetLineNum() : 0, node, message});
  }

  static std::string describe(const std::string& id, const std::string& name) {
    return name == id ? "'" + id + "'" : "'" + id + "' (name '" + name + "')";
  }

  TreeNode* buildNode(const tinyxml2::XMLElement* el, const TreeDefinition& def,
                      const Blackboard::Ptr& bb, const std::string& prefix, TreeNode* parent) {
    const std::string tag = el->Name();
    std::string id = tag;
    bool explicit_form = false;
    std::optional<NodeKind> explicit_kind;
    if (tag == "Action" || tag == "Condition" || tag == "Control" || tag == "Decorator") {
      explicit_form = true;
      explicit_kind = tag == "Action"      ? NodeKind::kAction
                      : tag == "Condition" ? NodeKind::kCondition
                      : tag == "Control"   ? NodeKind::kControl
                                           : NodeKind::kDecorator;
      const char* attr = el->Attribute("ID");
      if (attr == nullptr) {
        error(def, el, "<" + tag + ">", "the explicit form <" + tag + "> needs an ID attribute");
        return nullptr;
      }
      id = attr;
    }
    const bool is_subtree = tag == "SubTree";
    std::string subtree_id;
    if (is_subtree) {
      const char* attr = el->Attribute("ID");
      if (attr == nullptr) {
        error(def, el, "<SubTree>", "a <SubTree> needs an ID attribute");
        return nullptr;
      }
      subtree_id = attr;
      id = "SubTree";
    }
    const char* name_attr = el->Attribute("name");
    const std::string name = name_attr != nullptr ? name_attr : (is_subtree ? subtree_id : id);
    const std::string who = is_subtree ? "SubTree '" + subtree_id + "'" : describe(id, name);

    const auto reg = impl_.nodes.find(id);
    if (reg == impl_.nodes.end()) {
      error(def, el, who, "unknown node ID '" + id + "' (not registered)");
      return nullptr;
    }
    const NodeManifest& manifest = reg->second.manifest;
    if (explicit_kind && *explicit_kind != manifest.kind) {
      error(def, el, who,
            "<" + tag + "> used for a node of kind " + std::string(toString(manifest.kind)));
      return nullptr;
    }
    (void)explicit_form;

    // Children count.
    int child_count = 0;
    for (const tinyxml2::XMLElement* c = el->FirstChildElement(); c != nullptr;
         c = c->NextSiblingElement()) {
      ++child_count;
    }
    bool structure_ok = true;
    switch (manifest.kind) {
      case NodeKind::kAction:
      case NodeKind::kCondition:
        if (child_count > 0) {
          error(def, el, who,
                "a leaf node (" + std::string(toString(manifest.kind)) +
                    ") can not have children, it has " + std::to_string(child_count));
          structure_ok = false;
        }
        break;
      case NodeKind::kDecorator:
        if (child_count != 1) {
          error(def, el, who,
                "a decorator must have exactly one child, it has " + std::to_string(child_count));
          structure_ok = false;
        }
        break;
      case NodeKind::kControl:
        if (child_count == 0) {
          error(def, el, who, "a control node must have at least one child");
          structure_ok = false;
        }
        break;
      case NodeKind::kSubTree:
        if (child_count > 0) {
          error(def, el, who, "a <SubTree> can not have children");
          structure_ok = false;
        }
        break;
    }

    NodeConfig config;
    config.blackboard = bb;
    config.registration_id = id;
    config.context = tree_.context();
    if (is_subtree) config.attributes.emplace_back("ID", subtree_id);
    std::shared_ptr<NodeConditions> conditions;
    std::vector<std::pair<std::string, std::string>> port_attrs;  // or remaps for a SubTree
    bool ok = structure_ok;
    for (const tinyxml2::XMLAttribute* a = el->FirstAttribute(); a != nullptr; a = a->Next()) {
      const std::string attr = a->Name();
      const std::string value = a->Value();
      if (attr == "ID" && (explicit_form || is_subtree)) continue;
      config.attributes.emplace_back(attr, value);
      if (attr == "name" || isIgnoredAttribute(attr)) continue;
      int pre = -1, post = -1;
      if (isConditionAttribute(attr, pre, post)) {
        if (!conditions) conditions = std::make_shared<NodeConditions>();
        try {
          Script script = Script::parse(value);
          if (pre >= 0) conditions->pre[static_cast<std::size_t>(pre)] = std::move(script);
          if (post >= 0) conditions->post[static_cast<std::size_t>(post)] = std::move(script);
        } catch (const BtError& e) {
          error(def, el, who, attr + ": " + e.what());
          ok = false;
        }
        continue;
      }
      port_attrs.emplace_back(attr, value);
    }
    config.conditions = conditions;

    // Ports.
    std::vector<std::pair<std::string, std::string>> remaps;
    std::set<std::string> used;
    for (const PortInfo& info : manifest.ports) {
      PortBinding binding;
      binding.info = info;
      const auto found = std::find_if(port_attrs.begin(), port_attrs.end(),
                                      [&](const auto& p) { return p.first == info.name; });
      if (found != port_attrs.end()) {
        binding.raw = found->second;
        binding.is_set = true;
        used.insert(info.name);
      } else if (info.has_default) {
        binding.raw = info.default_text;
        binding.is_set = true;
      } else if (info.direction != PortDirection::kOutput) {
        error(def, el, who, "missing required input port '" + info.name + "'");
        ok = false;
        config.ports.push_back(std::move(binding));
        continue;
      }
      if (binding.is_set && !resolvePort(binding, bb, def, el, who)) ok = false;
      config.ports.push_back(std::move(binding));
    }
    for (const auto& [attr, value] : port_attrs) {
      if (used.count(attr) != 0) continue;
      if (is_subtree) {
        remaps.emplace_back(attr, value);
        continue;
      }
      std::string known;
      for (const PortInfo& info : manifest.ports) known += (known.empty() ? "" : ", ") + info.name;
      error(def, el, who,
            "unknown port '" + attr + "'" +
                (known.empty() ? " (this node has no ports)" : " (its ports: " + known + ")"));
      ok = false;
    }

    // The SubTree's definition, before creating anything.
    const TreeDefinition* sub_def = nullptr;
    if (is_subtree) {
      const auto it = definitions_.find(subtree_id);
      if (it == definitions_.end()) {
        error(def, el, who,
              "the SubTree '" + subtree_id + "' does not exist (no <BehaviorTree ID=\"" +
                  subtree_id + "\">)");
        return nullptr;
      }
      if (std::find(stack_.begin(), stack_.end(), subtree_id) != stack_.end()) {
        std::string chain;
        for (const std::string& s : stack_) chain += s + " -> ";
        error(def, el, who, "recursive SubTree: " + chain + subtree_id);
        return nullptr;
      }
      sub_def = &it->second;
    }
    if (!ok) {
      // Still look into the children, to report their problems too.
      for (const tinyxml2::XMLElement* c = el->FirstChildElement(); c != nullptr;
           c = c->NextSiblingElement()) {
        checkOnly(c, def, bb, prefix);
      }
      return nullptr;
    }

    if (tree_.nodes().size() >= 65535) {
      error(def, el, who, "the tree has more than 65535 nodes");
      return nullptr;
    }
    config.uid = static_cast<std::uint16_t>(tree_.nodes().size() + 1);
    config.path =
        prefix +
        (name == (is_subtree ? subtree_id : id) ? name + "::" + std::to_string(config.uid) : name);
    const std::string path = config.path;
    const std::uint16_t uid = config.uid;

    std::unique_ptr<TreeNode> created;
    try {
      created = reg->second.builder(name, config);
    } catch (const std::exception& e) {
      error(def, el, who, e.what());
      return nullptr;
    }
    if (!created) {
      error(def, el, who, "the builder returned no node");
      return nullptr;
    }
    TreeNode* node = tree_.adopt(std::move(created));
    (void)uid;
    attach(parent, node);

    if (is_subtree) {
      bool autoremap = false;
      if (const int index = node->portIndex("_autoremap"); index >= 0) {
        autoremap = node->getInputAt<bool>(static_cast<std::size_t>(index)).value_or(false);
      }
      // Ports of the subtree's <TreeNodesModel> that this use does not remap take their default
      // (a mandatory one, without default, is an error); with _autoremap the model is not used.
      if (const auto model = models_.find(subtree_id); model != models_.end() && !autoremap) {
        for (const factory_impl::SubtreeModelPort& port : model->second) {
          const bool given = std::any_of(remaps.begin(), remaps.end(),
                                         [&](const auto& r) { return r.first == port.name; });
          if (given) continue;
          if (!port.has_default) {
            error(def, el, who,
                  "the <TreeNodesModel> of SubTree '" + subtree_id + "' declares the port '" +
                      port.name + "' without a default, and it is not remapped here");
            continue;
          }
          remaps.emplace_back(port.name, port.default_text);
        }
      }
      Blackboard::Ptr child_bb = Blackboard::create(bb);
      for (const auto& [internal, external] : remaps) {
        std::string_view key;
        if (external == "=" || external == "{=}") {
          child_bb->addSubtreeRemapping(internal, internal);
        } else if (isBlackboardPointer(external, &key)) {
          child_bb->addSubtreeRemapping(internal, key);
        } else {
          // A literal is written into the subtree's own blackboard (never autoremapped).
          child_bb->set(internal, subtreeLiteral(external));
        }
      }
      child_bb->enableAutoRemapping(autoremap);
      SubtreeInstance instance;
      instance.tree_id = subtree_id;
      instance.path_prefix = path + "/";
      instance.blackboard = child_bb;
      instance.subtree_node = node;
      const std::size_t index = tree_.mutableSubtrees().size();
      tree_.mutableSubtrees().push_back(instance);
      stack_.push_back(subtree_id);
      const std::size_t before = tree_.nodes().size();
      buildNode(sub_def->element->FirstChildElement(), *sub_def, child_bb, path + "/", node);
      if (tree_.nodes().size() > before) {
        tree_.mutableSubtrees()[index].root = tree_.nodes()[before].get();
      }
      stack_.pop_back();
      return node;
    }

    for (const tinyxml2::XMLElement* c = el->FirstChildElement(); c != nullptr;
         c = c->NextSiblingElement()) {
      buildNode(c, def, bb, prefix, node);
    }
    return node;
  }

  // Reports the problems of a subtree whose parent could not be built, without building it.
  void checkOnly(const tinyxml2::XMLElement* el, const TreeDefinition& def,
                 const Blackboard::Ptr& bb, const std::string& prefix) {
    Tree scratch;
    Builder inner(impl_, definitions_, models_, scratch);
    inner.stack_ = stack_;
    // A placeholder blackboard: entries created while checking must not leak into the tree.
    (void)bb;
    inner.buildNode(el, def, Blackboard::create(), prefix, nullptr);
    for (Diagnostic& d : inner.diagnostics) diagnostics.push_back(std::move(d));
  }

  void attach(TreeNode* parent, TreeNode* node) {
    if (parent == nullptr) return;
    if (auto* control = dynamic_cast<ControlNode*>(parent)) {
      control->addChild(node);
    } else if (auto* decorator = dynamic_cast<DecoratorNode*>(parent)) {
      decorator->setChild(node);
    }
  }

  bool resolvePort(PortBinding& binding, const Blackboard::Ptr& bb, const TreeDefinition& def,
                   const tinyxml2::XMLElement* el, const std::string& who) {
    std::string_view key;
    if (binding.raw == "=" || binding.raw == "{=}") {
      binding.key = binding.info.name;
    } else if (isBlackboardPointer(binding.raw, &key)) {
      binding.key = std::string(key);
    } else if (binding.info.direction == PortDirection::kOutput) {
      error(def, el, who,
            "output port '" + binding.info.name + "' must name a blackboard key, like {" +
                binding.raw + "}");
      return false;
    }
    if (!binding.key.empty()) {
      binding.entry = bb->createEntry(binding.key, binding.info.type, binding.info.parse);
      return true;
    }
    if (binding.info.is_enum) {
      const auto it = impl_.enums->find(binding.raw);
      if (it != impl_.enums->end()) {
        binding.literal = Any(it->second);
        return true;
      }
    }
    if (binding.info.parse != nullptr) {
      try {
        binding.literal = binding.info.parse(binding.raw);
      } catch (const std::exception& e) {
        error(def, el, who,
              "port '" + binding.info.name + "': the value '" + binding.raw +
                  "' does not convert to " + binding.info.type_name + " (" + e.what() + ")");
        return false;
      }
    } else {
      binding.literal = Any(binding.raw);
    }
    return true;
  }

  const Factory::Impl& impl_;
  const DefinitionMap& definitions_;
  const SubtreeModelMap& models_;
  Tree& tree_;
  std::vector<std::string> stack_;
};

}  // namespace

Tree Factory::Impl::build(const DefinitionMap& definitions, const SubtreeModelMap& subtree_models,
                          const std::string& main_id, Blackboard::Ptr blackboard) const {
  Tree tree;
  tree.setEnums(std::make_shared<EnumTable>(*enums));
  if (!blackboard) blackboard = Blackboard::create();
  Builder builder(*this, definitions, subtree_models, tree);
  builder.buildMain(main_id, blackboard);
  if (!builder.diagnostics.empty()) throw BtError(std::move(builder.diagnostics));
  return tree;
}

}  // namespace evb::bt
