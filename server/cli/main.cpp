// evbsort: the command line (CLI11). Subcommands are registered from their cmd_<name>.cpp files.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <exception>
#include <iostream>

#include "server/cli/commands.h"

#ifndef EVB_SOURCE_ROOT
#define EVB_SOURCE_ROOT "."
#endif

int main(int argc, char** argv) {
  CLI::App app{"evbsort: a mobile manipulator sorts the parts of an EV battery pack into bins."};
  app.require_subcommand(1);
  evb::server::GlobalOptions globals;
  const char* env_root = std::getenv("EVBSORT_ROOT");
  globals.source_root = env_root != nullptr ? env_root : EVB_SOURCE_ROOT;
  app.add_option("--root", globals.source_root,
                 "Repository root holding assets/ and web/ (or EVBSORT_ROOT)")
      ->capture_default_str();
  app.add_option("--log-level", globals.log_level, "trace, debug, info, warn, error, off")
      ->capture_default_str();

  evb::server::Action action;
  evb::server::addMapCommand(app, globals, action);
  evb::server::addRunCommand(app, globals, action);
  evb::server::addTreeCommand(app, globals, action);
  evb::server::addServeCommand(app, globals, action);
  evb::server::addRunsCommand(app, globals, action);
  evb::server::addReportCommand(app, globals, action);
  evb::server::addCampaignCommand(app, globals, action);
  evb::server::addScenarioCommand(app, globals, action);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error);
  }
  spdlog::set_level(spdlog::level::from_str(globals.log_level));
  try {
    return action ? action() : 0;
  } catch (const std::exception& error) {
    std::cerr << "evbsort: " << error.what() << '\n';
    return 1;
  }
}
