// Rebuilds the tree of a stored run from its scenario and turns the run's "status" events into
// BehaviorTree.CPP transitions. Our engine numbers nodes as BehaviorTree.CPP's XMLParser does
// (depth-first, in creation order, a SubTree node before its body, from 1), so an event's uid
// is BehaviorTree.CPP's uid; each event's path is checked against the rebuilt tree, which
// catches a tree file edited since the run.
#include "server/cli/bt_log_export.h"

#include <tinyxml2.h>

#include <cmath>
#include <ctime>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bt/factory.h"
#include "bt/skills/skills.h"
#include "bt/tree.h"
#include "server/store/results_store.h"
#include "sim/scenario.h"

namespace evb::server {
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

std::uint8_t statusCode(const std::string& text) {
  static const std::map<std::string, std::uint8_t> kCodes = {
      {"IDLE", 0}, {"RUNNING", 1}, {"SUCCESS", 2}, {"FAILURE", 3}, {"SKIPPED", 4}};
  const auto it = kCodes.find(text);
  return it != kCodes.end() ? it->second : 0xff;
}

// The store's ISO 8601 UTC creation time as Unix microseconds (0 if it does not read).
std::int64_t unixMicroseconds(const std::string& iso) {
  std::tm tm{};
  std::istringstream in(iso);
  in >> std::get_time(&tm, "%Y-%m-%dT%H:%M:%SZ");
  if (in.fail()) return 0;
  return static_cast<std::int64_t>(timegm(&tm)) * 1000000;
}

struct LoadedTree {
  bt::Factory factory;
  bt::Tree tree;
  std::string file;
};

void loadTree(LoadedTree& loaded, const std::string& run_id, const std::string& scenario_name,
              const std::string& source_root) {
  sim::Scenario scenario;
  try {
    scenario =
        sim::loadScenario(sim::scenarioPath(scenario_name, source_root), source_root + "/assets");
  } catch (const std::exception& e) {
    throw ExportError("run " + run_id + ": its scenario '" + scenario_name +
                      "' no longer loads: " + e.what());
  }
  loaded.file = scenario.tree_file;
  try {
    // As the run builds it: the skills registered (for their models; nothing is ticked), the
    // scenario's main tree.
    skills::registerSkills(loaded.factory, nullptr);
    const std::string main_id = loaded.factory.registerBehaviorTreeFromFile(scenario.tree_file);
    loaded.tree = loaded.factory.createTree(main_id.empty() ? "SortBattery" : main_id);
  } catch (const std::exception& e) {
    throw ExportError("run " + run_id + ": the tree file " + scenario.tree_file +
                      " no longer loads: " + e.what());
  }
}

}  // namespace

std::vector<GrootNode> grootNodes(const bt::Tree& tree) {
  const GrootNaming naming(tree);
  std::vector<GrootNode> nodes;
  for (const auto& node : tree.nodes()) nodes.push_back({node->uid(), naming.path(*node)});
  return nodes;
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

GrootLog recordedGrootLog(const ResultsStore& store, const std::string& run_id,
                          std::optional<int> trial, const std::string& source_root) {
  const std::optional<StoredRun> run = store.run(run_id);
  if (!run) throw ExportError("no run '" + run_id + "' in " + store.path());

  std::map<int, std::vector<StoredEvent>> status_events;  // by trial
  for (std::uint64_t after = 0;;) {
    const std::vector<StoredEvent> page = store.events(run_id, after, 1000);
    if (page.empty()) break;
    for (const StoredEvent& event : page) {
      if (event.type == "status") status_events[event.trial].push_back(event);
    }
    after = page.back().sequence;
  }
  if (status_events.empty()) {
    throw ExportError("run " + run_id + " in " + store.path() +
                      " has no tree status events (nothing to replay)");
  }
  const int chosen = trial.value_or(status_events.begin()->first);
  const auto events = status_events.find(chosen);
  if (events == status_events.end()) {
    std::string trials;
    for (const auto& [t, list] : status_events)
      trials += (trials.empty() ? "" : ", ") + std::to_string(t);
    throw ExportError("run " + run_id + " has no tree status events in trial " +
                      std::to_string(chosen) + " (trials with events: " + trials + ")");
  }

  LoadedTree loaded;
  loadTree(loaded, run_id, run->record.scenario, source_root);

  GrootLog log;
  log.tree_xml = grootTreeXml(loaded.tree, loaded.factory);
  log.nodes = grootNodes(loaded.tree);
  log.start_unix_us = unixMicroseconds(run->created_at);
  const std::size_t node_count = loaded.tree.nodes().size();
  for (const StoredEvent& event : events->second) {
    const std::string where = "run " + run_id + ", event " + std::to_string(event.sequence);
    const nlohmann::json payload = nlohmann::json::parse(event.json, nullptr, false);
    if (!payload.is_object() || !payload.value("uid", nlohmann::json()).is_number_unsigned()) {
      throw ExportError(where + ": a status event without a node uid: " + event.json);
    }
    const std::uint64_t uid = payload["uid"].get<std::uint64_t>();
    const std::string path = payload.value("path", std::string());
    if (uid == 0 || uid > node_count) {
      throw ExportError(where + ": node uid " + std::to_string(uid) + " ('" + path +
                        "') is not in the tree of " + loaded.file + " (" +
                        std::to_string(node_count) + " nodes): the file changed since the run");
    }
    const bt::TreeNode& node = *loaded.tree.nodes()[uid - 1];
    if (!path.empty() && path != node.fullPath()) {
      throw ExportError(where + ": node uid " + std::to_string(uid) + " was '" + path + "', in " +
                        loaded.file + " it is '" + node.fullPath() +
                        "': the file changed since the run");
    }
    GrootTransition t;
    t.uid = static_cast<std::uint16_t>(uid);
    t.status = statusCode(payload.value("status", std::string()));
    t.previous = statusCode(payload.value("prev", std::string("IDLE")));
    if (t.status == 0xff || t.previous == 0xff) {
      throw ExportError(where + ": an unknown node status in " + event.json);
    }
    // Simulated time since the trial began; the events are in order, so it never goes back.
    t.time_us = std::llround(event.sim_time_s * 1e6);
    if (!log.transitions.empty()) t.time_us = std::max(t.time_us, log.transitions.back().time_us);
    log.transitions.push_back(t);
  }
  return log;
}

}  // namespace evb::server
