// The subcommands of the evbsort command line; each lives in its own cmd_<name>.cpp.
#pragma once

#include <CLI/App.hpp>
#include <functional>
#include <string>

namespace evb::server {

/// Options every subcommand may read (set on the top-level app).
struct GlobalOptions {
  std::string source_root;  // repository root holding assets/ and web/
  std::string log_level = "warn";
};

/// A subcommand registers its options on `app` and sets `action` to run when it is chosen;
/// the action returns the process exit code.
using Action = std::function<int()>;

void addMapCommand(CLI::App& app, const GlobalOptions& globals, Action& action);
void addTreeCommand(CLI::App& app, const GlobalOptions& globals, Action& action);
void addServeCommand(CLI::App& app, const GlobalOptions& globals, Action& action);
void addRunsCommand(CLI::App& app, const GlobalOptions& globals, Action& action);
void addRunCommand(CLI::App& app, const GlobalOptions& globals, Action& action);
void addReportCommand(CLI::App& app, const GlobalOptions& globals, Action& action);
void addCampaignCommand(CLI::App& app, const GlobalOptions& globals, Action& action);
void addScenarioCommand(CLI::App& app, const GlobalOptions& globals, Action& action);

/// The table (or JSON) of `evbsort report DB --by FIELDS [--plot DIR]`; returns the exit code.
int printStoreReport(const std::string& db, const std::string& by, bool as_json,
                     const std::string& plot_dir);

}  // namespace evb::server
