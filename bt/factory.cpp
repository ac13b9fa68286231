// Factory: the node registry, loading of BehaviorTree.CPP v4 XML documents (tinyxml2, with
// <include>) and the public API; tree_builder.cpp builds the trees.
#include "bt/factory.h"

#include <tinyxml2.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "bt/detail/factory_impl.h"
#include "bt/error.h"

namespace evb::bt {

namespace {

using factory_impl::DefinitionMap;
using factory_impl::LoadedText;
using factory_impl::TreeDefinition;

// Why `path` can not be read as a tree file ("" if it can), filling `text` when it can. Only
// regular files of at most Factory::kMaxFileBytes: a device (/dev/zero), a FIFO or a directory
// would make the read endless, block or fail strangely, and a huge file use all the memory.
std::string readTreeFile(const std::string& path, std::string& text) {
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) return "can not open the file";
  if (!std::filesystem::is_regular_file(status)) {
    return std::filesystem::is_directory(status) ? "not a regular file (a directory)"
                                                 : "not a regular file (a device, FIFO or socket)";
  }
  const std::string too_big = "the file is larger than " +
                              std::to_string(Factory::kMaxFileBytes >> 20) +
                              " MiB, the limit of a tree file";
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > Factory::kMaxFileBytes) return too_big;
  std::ifstream in(path, std::ios::binary);
  if (!in) return "can not open the file";
  // Read at most one byte more than the limit, in case the file grew since it was measured.
  text.clear();
  char buffer[65536];
  while (in) {
    in.read(buffer, sizeof(buffer));
    text.append(buffer, static_cast<std::size_t>(in.gcount()));
    if (text.size() > Factory::kMaxFileBytes) return too_big;
  }
  if (in.bad()) return "can not read the file";
  return "";
}

void loadSubtreeModels(const tinyxml2::XMLElement* model, const std::string& file, LoadedText& out,
                       std::vector<Diagnostic>& diagnostics) {
  for (const tinyxml2::XMLElement* sub = model->FirstChildElement("SubTree"); sub != nullptr;
       sub = sub->NextSiblingElement("SubTree")) {
    const char* id = sub->Attribute("ID");
    if (id == nullptr) {
      diagnostics.push_back(
          {file, sub->GetLineNum(), "<TreeNodesModel>", "a <SubTree> model needs an ID attribute"});
      continue;
    }
    std::vector<factory_impl::SubtreeModelPort>& ports = out.subtree_models[id];
    for (const tinyxml2::XMLElement* p = sub->FirstChildElement(); p != nullptr;
         p = p->NextSiblingElement()) {
      const std::string_view tag = p->Name();
      if (tag != "input_port" && tag != "output_port" && tag != "inout_port") continue;
      const char* name = p->Attribute("name");
      if (name == nullptr) {
        diagnostics.push_back({file, p->GetLineNum(), std::string("SubTree model '") + id + "'",
                               "<" + std::string(tag) + "> needs a name attribute"});
        continue;
      }
      factory_impl::SubtreeModelPort port;
      port.name = name;
      if (const char* value = p->Attribute("default")) {
        port.has_default = true;
        port.default_text = value;
      }
      ports.push_back(std::move(port));
    }
  }
}

std::string readFile(const std::string& path) {
  std::string text;
  const std::string problem = readTreeFile(path, text);
  if (!problem.empty()) throw BtError(std::vector<Diagnostic>{{path, 0, "", problem}});
  return text;
}

}  // namespace

void Factory::Impl::load(const std::string& text, const std::string& file, LoadedText& out,
                         std::vector<Diagnostic>& diagnostics, int depth) const {
  auto doc = std::make_shared<tinyxml2::XMLDocument>();
  if (doc->Parse(text.c_str(), text.size()) != tinyxml2::XML_SUCCESS) {
    diagnostics.push_back(
        {file, doc->ErrorLineNum(), "", std::string("malformed XML: ") + doc->ErrorStr()});
    return;
  }
  const tinyxml2::XMLElement* root = doc->RootElement();
  if (root == nullptr || std::string_view(root->Name()) != "root") {
    diagnostics.push_back({file, root != nullptr ? root->GetLineNum() : 1, "",
                           "the first element must be <root BTCPP_format=\"4\">"});
    return;
  }
  const char* format = root->Attribute("BTCPP_format");
  if (format == nullptr) {
    diagnostics.push_back({file, root->GetLineNum(), "",
                           "not a BehaviorTree.CPP v4 file: <root> has no BTCPP_format=\"4\""});
    return;
  }
  if (std::string_view(format) != "4") {
    diagnostics.push_back({file, root->GetLineNum(), "",
                           std::string("not a BehaviorTree.CPP v4 file: BTCPP_format=\"") + format +
                               "\" (only version 4 is supported)"});
    return;
  }
  if (const char* main = root->Attribute("main_tree_to_execute")) out.main_tree = main;
  for (const tinyxml2::XMLElement* el = root->FirstChildElement(); el != nullptr;
       el = el->NextSiblingElement()) {
    const std::string_view tag = el->Name();
    if (tag == "BehaviorTree") {
      std::string generated;
      const char* id = el->Attribute("ID");
      if (id == nullptr || *id == '\0') {
        // As BehaviorTree.CPP: an anonymous tree gets a generated ID.
        generated = "BehaviorTree_" + std::to_string(out.order.size());
        id = generated.c_str();
      }
      int children = 0;
      for (const tinyxml2::XMLElement* c = el->FirstChildElement(); c != nullptr;
           c = c->NextSiblingElement()) {
        ++children;
      }
      if (children != 1) {
        diagnostics.push_back({file, el->GetLineNum(), std::string("BehaviorTree '") + id + "'",
                               "a <BehaviorTree> must have exactly one root node, it has " +
                                   std::to_string(children)});
        continue;
      }
      if (out.definitions.count(id) != 0) {
        diagnostics.push_back({file, el->GetLineNum(), std::string("BehaviorTree '") + id + "'",
                               "the ID is defined twice"});
        continue;
      }
      out.definitions[id] = TreeDefinition{id, file, doc, el};
      out.order.emplace_back(id);
    } else if (tag == "TreeNodesModel") {
      // Our nodes are known from the registry; only the ports of subtrees matter here (their
      // defaults and which are mandatory, as BehaviorTree.CPP reads them).
      loadSubtreeModels(el, file, out, diagnostics);
    } else if (tag == "include") {
      const char* path = el->Attribute("path");
      if (path == nullptr) {
        diagnostics.push_back({file, el->GetLineNum(), "", "<include> without a path"});
        continue;
      }
      if (depth > 16) {
        diagnostics.push_back({file, el->GetLineNum(), "", "<include> nested too deeply"});
        continue;
      }
      std::filesystem::path included(path);
      if (included.is_relative()) included = std::filesystem::path(file).parent_path() / included;
      std::string included_text;
      const std::string problem = readTreeFile(included.string(), included_text);
      if (!problem.empty()) {
        diagnostics.push_back(
            {file, el->GetLineNum(), "", "<include> of '" + included.string() + "': " + problem});
        continue;
      }
      LoadedText sub;
      load(included_text, included.string(), sub, diagnostics, depth + 1);
      for (auto& [id, def] : sub.definitions) {
        if (out.definitions.count(id) == 0) {
          out.definitions[id] = def;
          out.order.push_back(id);
        }
      }
      for (auto& [id, ports] : sub.subtree_models) out.subtree_models.emplace(id, ports);
    } else {
      diagnostics.push_back({file, el->GetLineNum(), "",
                             "unexpected element <" + std::string(tag) +
                                 "> under <root> (expected <BehaviorTree>, <TreeNodesModel> or "
                                 "<include>)"});
    }
  }
}

// ---------------------------------------------------------------- Factory

Factory::Factory() : impl_(std::make_unique<Impl>()) { registerBuiltins(*this); }
Factory::~Factory() = default;

void Factory::registerBuilder(NodeManifest manifest, NodeBuilder builder) {
  const std::string id = manifest.id;
  impl_->nodes[id] = Impl::Registered{std::move(manifest), std::move(builder)};
}

void Factory::registerSimpleAction(const std::string& id, SimpleActionNode::Function function,
                                   PortsList ports) {
  NodeManifest manifest;
  manifest.id = id;
  manifest.kind = NodeKind::kAction;
  manifest.ports = std::move(ports);
  registerBuilder(std::move(manifest),
                  [function](const std::string& name, const NodeConfig& config) {
                    return std::make_unique<SimpleActionNode>(name, config, function);
                  });
}

void Factory::registerSimpleCondition(const std::string& id, SimpleConditionNode::Function function,
                                      PortsList ports) {
  NodeManifest manifest;
  manifest.id = id;
  manifest.kind = NodeKind::kCondition;
  manifest.ports = std::move(ports);
  registerBuilder(std::move(manifest),
                  [function](const std::string& name, const NodeConfig& config) {
                    return std::make_unique<SimpleConditionNode>(name, config, function);
                  });
}

void Factory::registerScriptingEnum(std::string_view name, std::int64_t value) {
  (*impl_->enums)[std::string(name)] = value;
}

void Factory::markAllBuiltin() {
  for (auto& [id, reg] : impl_->nodes) reg.manifest.builtin = true;
}

const NodeManifest* Factory::manifest(std::string_view id) const {
  const auto it = impl_->nodes.find(id);
  return it == impl_->nodes.end() ? nullptr : &it->second.manifest;
}

std::vector<const NodeManifest*> Factory::manifests() const {
  std::vector<const NodeManifest*> out;
  for (const auto& [id, reg] : impl_->nodes) out.push_back(&reg.manifest);
  return out;
}

std::string Factory::registerBehaviorTreeFromFile(const std::string& path) {
  return registerBehaviorTreeFromText(readFile(path), path);
}

std::string Factory::registerBehaviorTreeFromText(const std::string& xml,
                                                  const std::string& file_name) {
  LoadedText loaded;
  std::vector<Diagnostic> diagnostics;
  impl_->load(xml, file_name, loaded, diagnostics, 0);
  if (!diagnostics.empty()) throw BtError(std::move(diagnostics));
  for (auto& [id, def] : loaded.definitions) impl_->trees[id] = def;
  for (auto& [id, ports] : loaded.subtree_models) impl_->subtree_models[id] = ports;
  return loaded.main_tree;
}

std::vector<std::string> Factory::registeredBehaviorTrees() const {
  std::vector<std::string> out;
  for (const auto& [id, def] : impl_->trees) out.push_back(id);
  return out;
}

void Factory::clearRegisteredBehaviorTrees() {
  impl_->trees.clear();
  impl_->subtree_models.clear();
}

Tree Factory::createTree(const std::string& tree_id, Blackboard::Ptr blackboard) {
  return impl_->build(impl_->trees, impl_->subtree_models, tree_id, std::move(blackboard));
}

namespace {
std::string chooseMain(const LoadedText& loaded, const std::string& file,
                       std::vector<Diagnostic>& diagnostics, const DefinitionMap& all) {
  if (!loaded.main_tree.empty()) {
    if (all.count(loaded.main_tree) == 0) {
      diagnostics.push_back(
          {file, 1, "", "main_tree_to_execute='" + loaded.main_tree + "' names no <BehaviorTree>"});
    }
    return loaded.main_tree;
  }
  if (loaded.order.size() == 1) return loaded.order.front();
  if (loaded.order.empty()) {
    diagnostics.push_back({file, 1, "", "the file has no <BehaviorTree>"});
  } else {
    diagnostics.push_back(
        {file, 1, "", "several <BehaviorTree> and no main_tree_to_execute attribute in <root>"});
  }
  return "";
}
}  // namespace

Tree Factory::createTreeFromText(const std::string& xml, Blackboard::Ptr blackboard,
                                 const std::string& file_name) {
  LoadedText loaded;
  std::vector<Diagnostic> diagnostics;
  impl_->load(xml, file_name, loaded, diagnostics, 0);
  if (!diagnostics.empty()) throw BtError(std::move(diagnostics));
  DefinitionMap all = impl_->trees;
  for (auto& [id, def] : loaded.definitions) all[id] = def;
  factory_impl::SubtreeModelMap models = impl_->subtree_models;
  for (auto& [id, ports] : loaded.subtree_models) models[id] = ports;
  const std::string main = chooseMain(loaded, file_name, diagnostics, all);
  if (!diagnostics.empty()) throw BtError(std::move(diagnostics));
  return impl_->build(all, models, main, std::move(blackboard));
}

Tree Factory::createTreeFromFile(const std::string& path, Blackboard::Ptr blackboard) {
  return createTreeFromText(readFile(path), std::move(blackboard), path);
}

std::vector<Diagnostic> Factory::validateText(const std::string& xml, const std::string& file_name,
                                              std::string* summary) {
  LoadedText loaded;
  std::vector<Diagnostic> diagnostics;
  impl_->load(xml, file_name, loaded, diagnostics, 0);
  if (!diagnostics.empty()) return diagnostics;
  DefinitionMap all = impl_->trees;
  for (auto& [id, def] : loaded.definitions) all[id] = def;
  factory_impl::SubtreeModelMap models = impl_->subtree_models;
  for (auto& [id, ports] : loaded.subtree_models) models[id] = ports;
  const std::string main = chooseMain(loaded, file_name, diagnostics, all);
  if (!diagnostics.empty()) return diagnostics;
  try {
    Tree tree = impl_->build(all, models, main, nullptr);
    // Every definition must build, not only those the main tree reaches.
    for (const std::string& id : loaded.order) {
      bool reached = false;
      for (const SubtreeInstance& s : tree.subtrees()) reached = reached || s.tree_id == id;
      if (!reached) {
        try {
          impl_->build(all, models, id, nullptr);
        } catch (const BtError& e) {
          for (const Diagnostic& d : e.diagnostics()) diagnostics.push_back(d);
        }
      }
    }
    if (summary != nullptr && diagnostics.empty()) {
      *summary = file_name + ": valid BehaviorTree.CPP v4 file, main tree '" + main + "', " +
                 std::to_string(tree.nodes().size()) + " nodes, " +
                 std::to_string(loaded.order.size()) + " BehaviorTree definitions, " +
                 std::to_string(tree.subtrees().size() - 1) + " SubTree instances";
    }
  } catch (const BtError& e) {
    for (const Diagnostic& d : e.diagnostics()) diagnostics.push_back(d);
  } catch (const std::exception& e) {
    diagnostics.push_back({file_name, 0, "", e.what()});
  }
  return diagnostics;
}

std::vector<Diagnostic> Factory::validateFile(const std::string& path, std::string* summary) {
  std::string text;
  try {
    text = readFile(path);
  } catch (const BtError& e) {
    return e.diagnostics();
  }
  return validateText(text, path, summary);
}

}  // namespace evb::bt