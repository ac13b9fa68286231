// A real server on a loopback port for the API tests: results store in a temporary file, run
// manager, HTTP server; plus small helpers for JSON requests with httplib's client.
#pragma once

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "server/api/http_server.h"
#include "server/api/run_manager.h"
#include "server/store/results_store.h"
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
  const std::filesystem::path path = dir / (name + "_" + std::to_string(++counter) + ".db");
  // A store left by an earlier test process that had the same pid must not leak its runs in.
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) {
    std::filesystem::remove(path.string() + suffix);
  }
  return path.string();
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

/// A plain TCP connection to 127.0.0.1:port for what httplib's client will not send (no
/// Content-Length, raw bytes in the request line, a request that never ends). Every read waits at
/// most `timeout_s`, so a server that does not answer fails the test instead of hanging it.
class RawConnection {
 public:
  /// `source` is the loopback address to connect from ("127.0.0.1" unless given), so that a test
  /// can be many clients (the server counts event streams per client address).
  RawConnection(int port, double timeout_s = 3.0, const char* source = nullptr) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    if (fd_ < 0) return;
    if (source != nullptr) {
      sockaddr_in local{};
      local.sin_family = AF_INET;
      inet_pton(AF_INET, source, &local.sin_addr);
      if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof(local)) != 0) {
        error_ = errno;
        ::close(fd_);
        fd_ = -1;
        return;
      }
    }
    // connect() waits up to SO_SNDTIMEO: 5 s, as a full accept queue drops SYNs for a while.
    setTimeout(SO_SNDTIMEO, 5.0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<std::uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
      error_ = errno;
      ::close(fd_);
      fd_ = -1;
      return;
    }
    setTimeout(SO_RCVTIMEO, timeout_s);
    setTimeout(SO_SNDTIMEO, timeout_s);
  }
  ~RawConnection() {
    if (fd_ >= 0) ::close(fd_);
  }
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;

  bool connected() const { return fd_ >= 0; }
  /// errno of a failed connect().
  int error() const { return error_; }

  bool send(const std::string& bytes) {
    std::size_t sent = 0;
    while (fd_ >= 0 && sent < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) return false;
      sent += static_cast<std::size_t>(n);
    }
    return fd_ >= 0;
  }

  /// Reads until `marker` has arrived (returns everything read so far, marker included), the peer
  /// closes, or a read times out (then whatever came, possibly nothing).
  std::string readUntil(const std::string& marker) {
    char buffer[4096];
    while (fd_ >= 0 && (marker.empty() || received_.find(marker) == std::string::npos)) {
      const ssize_t n = ::recv(fd_, buffer, sizeof(buffer), 0);
      if (n <= 0) break;
      received_.append(buffer, static_cast<std::size_t>(n));
    }
    return received_;
  }
  /// Reads until the peer closes (or a read times out).
  std::string readAll() { return readUntil(""); }

 private:
  void setTimeout(int option, double seconds) {
    timeval tv{};
    tv.tv_sec = static_cast<time_t>(seconds);
    tv.tv_usec = static_cast<suseconds_t>((seconds - static_cast<double>(tv.tv_sec)) * 1e6);
    setsockopt(fd_, SOL_SOCKET, option, &tv, sizeof(tv));
  }

  int fd_ = -1;
  int error_ = 0;
  std::string received_;
};

/// One HTTP/1.1 exchange on a fresh connection (`Connection: close`): the whole answer, or "" when
/// none came within `timeout_s`.
inline std::string rawExchange(int port, const std::string& request, double timeout_s = 3.0) {
  RawConnection connection(port, timeout_s);
  if (!connection.connected() || !connection.send(request)) return "";
  return connection.readAll();
}

/// The status code of a raw answer ("HTTP/1.1 404 Not Found..." -> 404), 0 if there is none.
inline int rawStatus(const std::string& answer) {
  if (answer.rfind("HTTP/1.", 0) != 0 || answer.size() < 12) return 0;
  return std::atoi(answer.c_str() + 9);
}

/// The body of a raw answer (after the blank line; not de-chunked).
inline std::string rawBody(const std::string& answer) {
  const std::size_t end = answer.find("\r\n\r\n");
  return end == std::string::npos ? "" : answer.substr(end + 4);
}

/// The `error` object of a raw answer's JSON body ({} when the body is not such an error).
inline json rawError(const std::string& answer) {
  const json body = json::parse(rawBody(answer), nullptr, false);
  if (!body.is_object() || !body.contains("error") || !body["error"].is_object()) {
    return json::object();
  }
  return body["error"];
}

/// A header of a raw answer (case-insensitive name), "" when absent.
inline std::string rawHeader(const std::string& answer, const std::string& name) {
  const std::size_t end = answer.find("\r\n\r\n");
  std::size_t at = answer.find("\r\n");
  while (at != std::string::npos && at < end) {
    const std::size_t next = answer.find("\r\n", at + 2);
    const std::string line = answer.substr(at + 2, next - at - 2);
    const std::size_t colon = line.find(':');
    if (colon != std::string::npos && colon == name.size() &&
        std::equal(name.begin(), name.end(), line.begin(),
                   [](char a, char b) { return std::tolower(a) == std::tolower(b); })) {
      const std::size_t value = line.find_first_not_of(' ', colon + 1);
      return value == std::string::npos ? "" : line.substr(value);
    }
    at = next;
  }
  return "";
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
