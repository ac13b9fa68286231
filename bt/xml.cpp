// Writers: a tree back to v4 XML, the TreeNodesModel of a factory, a text picture of a tree.
#include "bt/xml.h"

#include <tinyxml2.h>

#include <set>
#include <sstream>

#include "bt/factory.h"
#include "bt/tree.h"

namespace evb::bt {

namespace {

std::string toText(tinyxml2::XMLDocument& doc) {
  tinyxml2::XMLPrinter printer;
  doc.Print(&printer);
  return std::string(printer.CStr(), static_cast<std::size_t>(printer.CStrSize() - 1));
}

const SubtreeInstance* instanceOf(const Tree& tree, const TreeNode* subtree_node) {
  for (const SubtreeInstance& s : tree.subtrees()) {
    if (s.subtree_node == subtree_node) return &s;
  }
  return nullptr;
}

class TreeWriter {
 public:
  TreeWriter(const Tree& tree, tinyxml2::XMLDocument& doc, tinyxml2::XMLElement* root)
      : tree_(tree), doc_(doc), root_(root) {}

  void writeDefinition(const SubtreeInstance& instance) {
    if (!written_.insert(instance.tree_id).second) return;
    tinyxml2::XMLElement* bt = doc_.NewElement("BehaviorTree");
    bt->SetAttribute("ID", instance.tree_id.c_str());
    root_->InsertEndChild(bt);
    if (instance.root != nullptr) writeNode(*instance.root, bt);
  }

 private:
  void writeNode(const TreeNode& node, tinyxml2::XMLElement* parent) {
    const NodeConfig& config = node.config();
    const bool is_subtree = node.kind() == NodeKind::kSubTree;
    tinyxml2::XMLElement* el =
        doc_.NewElement(is_subtree ? "SubTree" : config.registration_id.c_str());
    for (const auto& [name, value] : config.attributes)
      el->SetAttribute(name.c_str(), value.c_str());
    parent->InsertEndChild(el);
    if (is_subtree) {
      if (const SubtreeInstance* instance = instanceOf(tree_, &node)) pending_.push_back(instance);
      return;
    }
    for (std::size_t i = 0; i < node.childrenCount(); ++i) writeNode(*node.child(i), el);
  }

 public:
  std::vector<const SubtreeInstance*> pending_;

 private:
  const Tree& tree_;
  tinyxml2::XMLDocument& doc_;
  tinyxml2::XMLElement* root_;
  std::set<std::string> written_;
};

const char* directionTag(PortDirection direction) {
  switch (direction) {
    case PortDirection::kInput:
      return "input_port";
    case PortDirection::kOutput:
      return "output_port";
    case PortDirection::kInOut:
      return "inout_port";
  }
  return "input_port";
}

}  // namespace

std::string writeTreeToXml(const Tree& tree) {
  tinyxml2::XMLDocument doc;
  tinyxml2::XMLElement* root = doc.NewElement("root");
  root->SetAttribute("BTCPP_format", "4");
  doc.InsertFirstChild(root);
  if (tree.subtrees().empty()) return toText(doc);
  root->SetAttribute("main_tree_to_execute", tree.subtrees().front().tree_id.c_str());
  TreeWriter writer(tree, doc, root);
  writer.writeDefinition(tree.subtrees().front());
  // Breadth-first over the included subtrees, each definition once.
  for (std::size_t i = 0; i < writer.pending_.size(); ++i)
    writer.writeDefinition(*writer.pending_[i]);
  return toText(doc);
}

std::string writeTreeNodesModelXml(const Factory& factory, bool include_builtin) {
  tinyxml2::XMLDocument doc;
  tinyxml2::XMLElement* root = doc.NewElement("root");
  root->SetAttribute("BTCPP_format", "4");
  doc.InsertFirstChild(root);
  tinyxml2::XMLElement* model = doc.NewElement("TreeNodesModel");
  root->InsertEndChild(model);
  for (const NodeManifest* m : factory.manifests()) {
    if (m->builtin && !include_builtin) continue;
    if (m->kind == NodeKind::kSubTree) continue;
    tinyxml2::XMLElement* el = doc.NewElement(std::string(toString(m->kind)).c_str());
    el->SetAttribute("ID", m->id.c_str());
    for (const PortInfo& port : m->ports) {
      tinyxml2::XMLElement* p = doc.NewElement(directionTag(port.direction));
      p->SetAttribute("name", port.name.c_str());
      if (!port.type_name.empty()) p->SetAttribute("type", port.type_name.c_str());
      if (port.has_default) p->SetAttribute("default", port.default_text.c_str());
      if (!port.description.empty()) p->SetText(port.description.c_str());
      el->InsertEndChild(p);
    }
    if (!m->description.empty()) {
      tinyxml2::XMLElement* d = doc.NewElement("description");
      d->SetText(m->description.c_str());
      el->InsertEndChild(d);
    }
    model->InsertEndChild(el);
  }
  return toText(doc);
}

std::string printTree(const Tree& tree, bool with_status) {
  std::ostringstream out;
  tree.applyVisitor([&](TreeNode& node, int depth) {
    out << std::string(static_cast<std::size_t>(depth) * 2, ' ');
    const NodeConfig& config = node.config();
    const bool is_subtree = node.kind() == NodeKind::kSubTree;
    std::string id = config.registration_id;
    std::string subtree_id;
    for (const auto& [k, v] : config.attributes) {
      if (is_subtree && k == "ID") subtree_id = v;
    }
    out << (is_subtree ? "SubTree " + subtree_id : id);
    if (node.name() != (is_subtree ? subtree_id : id)) out << " '" << node.name() << "'";
    std::string attrs;
    for (const auto& [k, v] : config.attributes) {
      if (k == "name" || k == "ID") continue;
      attrs += (attrs.empty() ? "" : " ") + k + "=" + v;
    }
    if (!attrs.empty()) out << "  [" << attrs << "]";
    if (with_status) out << "  " << toString(node.status());
    out << "\n";
  });
  return out.str();
}

}  // namespace evb::bt
