// A real server on a loopback port for the API tests: results store in a temporary file, run
// manager, HTTP server; plus small helpers for JSON requests with httplib's client.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "server/api/http_server.h"
#include "server/store/results_store.h"
#include "server/api/run_manager.h"
// After Eigen (via run.h): httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen.
#include <httplib.h>

namespace evb::server::testing {

using nlohmann::json;

/// The repository root the server serves (EVB_TEST_SOURCE_ROOT overrides it).
inline std::string sourceRoot() {
  if (const char* root = std::getenv("EVB_TEST_SOURCE_ROOT")) return root;
  return EVB_SOURCE_ROOT;
}

inline std::string tempPath(const std::string& name) {
  static int counter = 0;
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / ("evb_server_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  return (dir / (name + "_" + std::to_string(++counter) + ".db")).string();
}

/// One server with its store and manager; restartable on the same store file.
class TestServer {
 public:
  explicit TestServer(std::string db_path = tempPath("api"), std::string token = "",
                      std::string host = "127.0.0.1")
      : db_path_(std::move(db_path)) {
    store_ = std::make_unique<ResultsStore>(db_path_);
    RunManager::Options options;
    options.source_root = sourceRoot();
    options.max_active_runs = 2;
    options.flush_period = std::chrono::milliseconds(50);
    manager_ = std::make_unique<RunManager>(options, *store_);
    HttpServerOptions server_options;
    server_options.host = host;
    server_options.port = 0;
    server_options.token = std::move(token);
    server_options.source_root = sourceRoot();
    server_options.max_body_bytes = 16 * 1024;
    server_ = std::make_unique<HttpServer>(server_options, *manager_);
    port_ = server_->start();
  }
  ~TestServer() {
    server_->stop();
    manager_->shutdown();
  }

  int port() const { return port_; }
  const std::string& dbPath() const { return db_path_; }
  RunManager& manager() { return *manager_; }
  ResultsStore& store() { return *store_; }

  httplib::Client client(const std::string& token = "") const {
    httplib::Client client("127.0.0.1", port_);
    client.set_read_timeout(30, 0);
    if (!token.empty()) client.set_bearer_token_auth(token.c_str());
    return client;
  }

 private:
  std::string db_path_;
  std::unique_ptr<ResultsStore> store_;
  std::unique_ptr<RunManager> manager_;
  std::unique_ptr<HttpServer> server_;
  int port_ = 0;
};

/// The body of an error answer, checked for the contract's shape.
inline json errorOf(const httplib::Result& result) {
  EXPECT_TRUE(result);
  if (!result) return json::object();
  EXPECT_EQ(result->get_header_value("Content-Type"), "application/json");
  const json body = json::parse(result->body, nullptr, false);
  EXPECT_TRUE(body.is_object() && body.contains("error")) << result->body;
  if (!body.is_object() || !body.contains("error")) return json::object();
  const json& error = body["error"];
  EXPECT_TRUE(error["code"].is_string());
  EXPECT_TRUE(error["message"].is_string());
  EXPECT_TRUE(error["where"].is_string());
  return error;
}

inline json bodyOf(const httplib::Result& result) {
  EXPECT_TRUE(result);
  if (!result) return json::object();
  return json::parse(result->body, nullptr, false);
}

/// Polls `condition` every 20 ms until it holds or `timeout_s` passes.
inline bool waitFor(const std::function<bool()>& condition, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return condition();
}

}  // namespace evb::server::testing
