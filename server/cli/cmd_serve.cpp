// `evbsort serve`: the REST/SSE API and the operator page until SIGINT/SIGTERM.
#include <spdlog/spdlog.h>

#include <csignal>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <optional>

#include "server/api/http_server.h"
#include "server/api/run_manager.h"
#include "server/cli/commands.h"
#include "server/store/results_store.h"

namespace evb::server {

void addServeCommand(CLI::App& app, const GlobalOptions& globals, Action& action) {
  struct Options {
    std::string host = "127.0.0.1";
    int port = 8080;
    std::string db = "evbsort.db";
    std::string token;
    int max_runs = 4;
    std::optional<int> groot2_port;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand("serve", "Serve the REST API and the operator page");
  command->add_option("--host", options->host, "Address to bind (not loopback needs a token)")
      ->capture_default_str();
  command->add_option("--port", options->port, "Port (0 = any free port)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  command->add_option("--db", options->db, "SQLite results store")->capture_default_str();
  command->add_option("--token", options->token,
                      "Access token every API request must carry (or EVBSORT_TOKEN)");
  command->add_option("--max-runs", options->max_runs, "Runs active at once")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  command
      ->add_option("--groot2-port", options->groot2_port,
                   "Groot2 live monitoring: run n (from 0) on port P + 2n (off by default)")
      ->check(CLI::Range(1, 65534));
  command->callback([&globals, &action, options] {
    action = [&globals, options]() -> int {
      // Block the signals before any thread starts, so only sigwait below receives them.
      sigset_t signals;
      sigemptyset(&signals);
      sigaddset(&signals, SIGINT);
      sigaddset(&signals, SIGTERM);
      pthread_sigmask(SIG_BLOCK, &signals, nullptr);
      std::string token = options->token;
      if (token.empty()) {
        if (const char* env = std::getenv("EVBSORT_TOKEN")) token = env;
      }
      ResultsStore store(options->db);
      RunManager::Options manager_options;
      manager_options.source_root = globals.source_root;
      manager_options.max_active_runs = options->max_runs;
      manager_options.groot2_port = options->groot2_port;
      // The Groot2 protocol has no access control: it leaves loopback only with the API, when
      // that is bound elsewhere behind a token.
      const bool loopback = options->host == "127.0.0.1" || options->host == "localhost";
      if (!loopback && !token.empty()) manager_options.groot2_host = options->host;
      RunManager manager(manager_options, store);
      HttpServerOptions server_options;
      server_options.host = options->host;
      server_options.port = options->port;
      server_options.token = token;
      server_options.source_root = globals.source_root;
      HttpServer server(server_options, manager);
      try {
        const int port = server.start();
        // The first line on stdout names the address (scripts and tests read it).
        std::cout << "evbsort serve: listening on http://" << options->host << ":" << port
                  << "/ (store " << options->db << (token.empty() ? "" : ", token required") << ")"
                  << std::endl;
        if (options->groot2_port) {
          std::cout << "Groot2: run n connects to " << manager_options.groot2_host << ":"
                    << *options->groot2_port << " + 2n (GET /api/runs/{id} gives groot2_port)"
                    << std::endl;
        }
        int received = 0;
        sigwait(&signals, &received);
        spdlog::info("serve: signal {}, stopping", received);
      } catch (const std::invalid_argument& error) {
        std::cerr << "evbsort serve: " << error.what() << '\n';
        return 2;
      } catch (const std::runtime_error& error) {  // cannot bind: "port P on HOST is in use"
        std::cerr << "evbsort serve: " << error.what() << '\n';
        manager.shutdown();
        return 1;
      }
      server.stop();
      manager.shutdown();
      return 0;
    };
  });
}

}  // namespace evb::server
