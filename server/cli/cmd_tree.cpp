// `evbsort tree ...`: validate, print, model, benchmark and run BehaviorTree.CPP v4 trees.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "bt/factory.h"
#include "bt/skills/skills.h"
#include "bt/tree.h"
#include "bt/xml.h"
#include "server/cli/commands.h"

namespace evb::server {

namespace {

// The factory of the command line: built-in nodes, plus the robot's skills once they exist
// (their registration call goes here).
std::unique_ptr<bt::Factory> makeFactory() {
  auto factory = std::make_unique<bt::Factory>();
  // The robot's skills, for their models only (no robot is attached to a validated tree).
  skills::registerSkills(*factory, nullptr);
  return factory;
}

nlohmann::json toJson(const bt::Any& value) {
  switch (value.kind()) {
    case bt::Any::Kind::kBool:
      return value.cast<bool>();
    case bt::Any::Kind::kInt:
      return value.cast<std::int64_t>();
    case bt::Any::Kind::kDouble: {
      // JSON has no infinity or NaN (nlohmann writes null): write the text that reads back as
      // the double (docs/bt.md).
      const double v = value.cast<double>();
      if (std::isfinite(v)) return v;
      return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
    }
    case bt::Any::Kind::kString:
      return value.cast<std::string>();
    default:
      return value.toString();
  }
}

int printDiagnostics(const bt::BtError& error) {
  for (const bt::Diagnostic& d : error.diagnostics()) std::cerr << d.toString() << '\n';
  return 1;
}

}  // namespace

void addTreeCommand(CLI::App& app, const GlobalOptions& globals, Action& action) {
  (void)globals;
  CLI::App* tree =
      app.add_subcommand("tree", "Behaviour trees: validate, print, models, bench, run");
  tree->require_subcommand(1);

  struct Options {
    std::string file;
    long ticks = 100000;
    long max_ticks = 100000;
    std::uint64_t max_node_ticks = bt::Tree::kDefaultMaxNodeTicks;
    bool json = false;
    bool no_builtin = false;
    bool status = false;
  };
  auto o = std::make_shared<Options>();

  CLI::App* validate = tree->add_subcommand("validate", "Check a tree file; list its errors");
  validate->add_option("file", o->file, "BehaviorTree.CPP v4 XML file")->required();
  validate->callback([&action, o] {
    action = [o]() -> int {
      auto factory = makeFactory();
      std::string summary;
      const std::vector<bt::Diagnostic> diagnostics = factory->validateFile(o->file, &summary);
      if (diagnostics.empty()) {
        std::cout << summary << '\n';
        return 0;
      }
      for (const bt::Diagnostic& d : diagnostics) std::cerr << d.toString() << '\n';
      std::cerr << o->file << ": " << diagnostics.size() << " error(s)\n";
      return 1;
    };
  });

  CLI::App* models = tree->add_subcommand("models", "Print the TreeNodesModel of every node");
  models->add_flag("--no-builtin", o->no_builtin, "Leave out the built-in nodes");
  models->callback([&action, o] {
    action = [o]() -> int {
      auto factory = makeFactory();
      std::cout << bt::writeTreeNodesModelXml(*factory, !o->no_builtin);
      return 0;
    };
  });

  CLI::App* print = tree->add_subcommand("print", "Print an indented picture of a tree");
  print->add_option("file", o->file, "BehaviorTree.CPP v4 XML file")->required();
  print->callback([&action, o] {
    action = [o]() -> int {
      auto factory = makeFactory();
      try {
        bt::Tree t = factory->createTreeFromFile(o->file);
        std::cout << bt::printTree(t);
        return 0;
      } catch (const bt::BtError& error) {
        return printDiagnostics(error);
      }
    };
  });

  CLI::App* bench =
      tree->add_subcommand("bench", "Tick a tree N times; print node ticks per second");
  bench->add_option("file", o->file, "BehaviorTree.CPP v4 XML file")->required();
  bench->add_option("--ticks", o->ticks, "Root ticks")->capture_default_str();
  bench->add_flag("--json", o->json, "One JSON line");
  bench->callback([&action, o] {
    action = [o]() -> int {
      auto factory = makeFactory();
      try {
        bt::Tree t = factory->createTreeFromFile(o->file);
        // One warm-up tick, which also counts the nodes a root tick visits.
        t.tickExactlyOnce();
        const std::uint64_t per_tick = t.context()->tick_count;
        t.haltTree();
        const std::uint64_t before = t.context()->tick_count;
        const auto start = std::chrono::steady_clock::now();
        for (long i = 0; i < o->ticks; ++i) t.tickExactlyOnce();
        const double elapsed =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const double node_ticks = static_cast<double>(t.context()->tick_count - before);
        const double rate = elapsed > 0 ? node_ticks / elapsed : 0.0;
        if (o->json) {
          std::cout << nlohmann::json({{"node_ticks_per_s", rate},
                                       {"nodes_per_root_tick", per_tick},
                                       {"root_ticks", o->ticks}})
                           .dump()
                    << '\n';
        } else {
          std::printf("%s: %zu nodes, %llu node ticks per root tick, %ld root ticks in %.3f s\n",
                      o->file.c_str(), t.nodes().size(), static_cast<unsigned long long>(per_tick),
                      o->ticks, elapsed);
          std::printf("node ticks per second: %.4g (%.2f ns per node tick)\n", rate,
                      rate > 0 ? 1e9 / rate : 0.0);
        }
        return 0;
      } catch (const bt::BtError& error) {
        return printDiagnostics(error);
      }
    };
  });

  CLI::App* run = tree->add_subcommand(
      "run", "Run a tree until its root stops RUNNING (the clock jumps to the next timer)");
  run->add_option("file", o->file, "BehaviorTree.CPP v4 XML file")->required();
  run->add_option("--max-ticks", o->max_ticks, "Give up after this many root ticks")
      ->capture_default_str();
  run->add_option("--max-node-ticks", o->max_node_ticks,
                  "Give up after this many node ticks (an endless loop of instant children, "
                  "such as Repeat num_cycles=-1 over AlwaysSuccess, can tick nodes forever "
                  "within few root ticks); 0: no limit")
      ->capture_default_str();
  run->add_flag("--json", o->json, "One JSON line");
  run->callback([&action, o] {
    action = [o]() -> int {
      auto factory = makeFactory();
      try {
        bt::Tree t = factory->createTreeFromFile(o->file);
        const bt::Tree::RunResult result = t.runToCompletion(o->max_ticks, o->max_node_ticks);
        const bt::NodeStatus status = result.status;
        const long ticks = result.root_ticks;
        nlohmann::json blackboard = nlohmann::json::object();
        const bt::Blackboard::Ptr bb = t.rootBlackboard();
        for (const std::string& key : bb->keys()) {
          const bt::Blackboard::Entry* entry = bb->getEntry(key);
          if (entry != nullptr && !entry->value.empty()) blackboard[key] = toJson(entry->value);
        }
        if (o->json) {
          nlohmann::json out = {{"status", std::string(bt::toString(status))},
                                {"root_ticks", ticks},
                                {"node_ticks", result.node_ticks},
                                {"blackboard", blackboard}};
          if (result.node_tick_limit_reached) out["stopped_by"] = "max-node-ticks";
          std::cout << out.dump() << '\n';
        } else {
          std::cout << "status: " << bt::toString(status) << "\nroot_ticks: " << ticks
                    << "\ntree_time_s: " << t.timeS() << "\nblackboard:\n";
          for (const auto& [key, value] : blackboard.items()) {
            std::cout << "  " << key << " = " << value.dump() << '\n';
          }
        }
        if (result.node_tick_limit_reached) {
          std::cerr << o->file << ": error: stopped after " << result.node_ticks
                    << " node ticks (the --max-node-ticks limit) in " << ticks
                    << " root ticks, the tree still RUNNING: an endless loop of instant "
                       "children (Repeat num_cycles=\"-1\" over a synchronous node?)\n";
        }
        return bt::isCompleted(status) ? 0 : 1;
      } catch (const bt::BtError& error) {
        return printDiagnostics(error);
      }
    };
  });
}

}  // namespace evb::server
