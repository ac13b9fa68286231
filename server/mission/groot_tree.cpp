// BehaviorTree.CPP's names of a tree's nodes and subtree instances and its WriteTreeToXML form,
// from our tree: our engine numbers nodes as BehaviorTree.CPP's XMLParser does, so the uids
// written here are the ones BehaviorTree.CPP would give.
#include "server/mission/groot_tree.h"

#include <tinyxml2.h>

#include "bt/factory.h"
#include "bt/tree.h"

namespace evb::mission {
namespace {

bool hasAttribute(const bt::TreeNode& node, const std::string& name) {
  for (const auto& [key, value] : node.config().attributes) {
    if (key == name) return true;
  }
  return false;
}

std::string subtreeId(const bt::TreeNode& node) {
  for (const auto& [key, value] : node.config().attributes) {
    if (key == "ID") return value;
  }
  return node.name();
}

// BehaviorTree.CPP's names of the nodes and of the subtree instances (XMLParser::PImpl::
// createNodeFromXML and recursivelyCreateSubtree).
class GrootNaming {
 public:
  explicit GrootNaming(const bt::Tree& tree)
      : tree_(tree), paths_(tree.nodes().size()), instances_(tree.subtrees().size()) {
    if (!tree.subtrees().empty() && tree.subtrees().front().root != nullptr) {
      visit(*tree.subtrees().front().root, "", "");
    }
  }
  const std::string& path(const bt::TreeNode& node) const { return paths_.at(node.uid() - 1); }
  const std::string& instance(std::size_t index) const { return instances_.at(index); }

 private:
  void visit(const bt::TreeNode& node, const std::string& prefix, const std::string& instance) {
    const bool is_subtree = node.kind() == bt::NodeKind::kSubTree;
    const std::string type_id = is_subtree ? subtreeId(node) : node.registrationId();
    const std::string uid = std::to_string(node.uid());
    paths_.at(node.uid() - 1) = prefix + node.name() + (node.name() == type_id ? "::" + uid : "");
    if (!is_subtree) {
      for (std::size_t i = 0; i < node.childrenCount(); ++i)
        visit(*node.child(i), prefix, instance);
      return;
    }
    const std::vector<bt::SubtreeInstance>& subtrees = tree_.subtrees();
    for (std::size_t i = 0; i < subtrees.size(); ++i) {
      if (subtrees[i].subtree_node != &node) continue;
      // An unnamed SubTree's instance is "<ID>::<uid>", a named one's its name.
      instances_[i] = (instance.empty() ? "" : instance + "/") +
                      (hasAttribute(node, "name") ? node.name() : type_id + "::" + uid);
      if (subtrees[i].root != nullptr) visit(*subtrees[i].root, instances_[i] + "/", instances_[i]);
    }
  }

  const bt::Tree& tree_;
  std::vector<std::string> paths_;
  std::vector<std::string> instances_;
};

bool isMetadataAttribute(const std::string& name) {
  return name == "name" || name == "ID" || name == "_uid" || name == "_fullpath" ||
         name == "_description";
}

void addNode(const bt::TreeNode& node, const GrootNaming& naming, tinyxml2::XMLDocument& doc,
             tinyxml2::XMLElement* parent) {
  const bool is_subtree = node.kind() == bt::NodeKind::kSubTree;
  tinyxml2::XMLElement* el = doc.NewElement(is_subtree ? "SubTree" : node.registrationId().c_str());
  if (is_subtree) {
    el->SetAttribute("ID", subtreeId(node).c_str());
    el->SetAttribute("_fullpath", naming.path(node).c_str());
  } else {
    el->SetAttribute("name", node.name().c_str());
  }
  el->SetAttribute("_uid", node.uid());
  for (const auto& [key, value] : node.config().attributes) {
    if (!isMetadataAttribute(key)) el->SetAttribute(key.c_str(), value.c_str());
  }
  parent->InsertEndChild(el);
  if (is_subtree) return;  // its body is its instance's <BehaviorTree>
  for (std::size_t i = 0; i < node.childrenCount(); ++i) addNode(*node.child(i), naming, doc, el);
}

const char* portTag(bt::PortDirection direction) {
  switch (direction) {
    case bt::PortDirection::kInput:
      return "input_port";
    case bt::PortDirection::kOutput:
      return "output_port";
    case bt::PortDirection::kInOut:
      return "inout_port";
  }
  return "input_port";
}

void addModels(const bt::Factory& factory, tinyxml2::XMLDocument& doc,
               tinyxml2::XMLElement* parent) {
  tinyxml2::XMLElement* models = doc.NewElement("TreeNodesModel");
  parent->InsertEndChild(models);
  for (const bt::NodeManifest* m : factory.manifests()) {
    tinyxml2::XMLElement* el = doc.NewElement(std::string(bt::toString(m->kind)).c_str());
    el->SetAttribute("ID", m->id.c_str());
    for (const bt::PortInfo& port : m->ports) {
      tinyxml2::XMLElement* p = doc.NewElement(portTag(port.direction));
      p->SetAttribute("name", port.name.c_str());
      if (!port.type_name.empty()) p->SetAttribute("type", port.type_name.c_str());
      if (port.has_default) p->SetAttribute("default", port.default_text.c_str());
      if (!port.description.empty()) p->SetText(port.description.c_str());
      el->InsertEndChild(p);
    }
    models->InsertEndChild(el);
  }
}

}  // namespace

std::vector<std::string> grootFullPaths(const bt::Tree& tree) {
  const GrootNaming naming(tree);
  std::vector<std::string> paths;
  for (const auto& node : tree.nodes()) paths.push_back(naming.path(*node));
  return paths;
}

std::string grootTreeXml(const bt::Tree& tree, const bt::Factory& factory) {
  const GrootNaming naming(tree);
  tinyxml2::XMLDocument doc;
  tinyxml2::XMLElement* root = doc.NewElement("root");
  root->SetAttribute("BTCPP_format", 4);
  doc.InsertFirstChild(root);
  for (std::size_t i = 0; i < tree.subtrees().size(); ++i) {
    const bt::SubtreeInstance& instance = tree.subtrees()[i];
    tinyxml2::XMLElement* bt = doc.NewElement("BehaviorTree");
    bt->SetAttribute("ID", instance.tree_id.c_str());
    bt->SetAttribute("_fullpath", naming.instance(i).c_str());
    root->InsertEndChild(bt);
    if (instance.root != nullptr) addNode(*instance.root, naming, doc, bt);
  }
  addModels(factory, doc, root);
  tinyxml2::XMLPrinter printer;
  doc.Print(&printer);
  return std::string(printer.CStr(), static_cast<std::size_t>(printer.CStrSize() - 1));
}

}  // namespace evb::mission
