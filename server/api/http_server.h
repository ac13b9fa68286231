// The operator server: the REST/SSE API under /api and the web page from web/, on cpp-httplib.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

namespace evb::server {

class RunManager;

/// How the server listens and whom it lets in.
struct HttpServerOptions {
  std::string host = "127.0.0.1";
  int port = 8080;                         // 0 = any free port (tests)
  std::string token;                       // required (non-empty) unless host is loopback
  std::string source_root;                 // repository root: assets/, web/, server/api/openapi.json
  std::size_t max_body_bytes = 64 * 1024;  // larger request bodies are refused with 413
  int threads = 48;                        // event streams and keep-alive clients each hold one
};

/// Serves the API and the page. Guarantees: it binds 127.0.0.1 unless told otherwise and refuses
/// to start on another address without a token; with a token, every /api request needs
/// `Authorization: Bearer <token>`; static files come only from <source_root>/web.
class HttpServer {
 public:
  HttpServer(HttpServerOptions options, RunManager& manager);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// Binds and serves on a background thread; returns the bound port. Throws std::invalid_argument
  /// (a non-loopback host without a token) or std::runtime_error (cannot bind).
  int start();
  /// Stops listening, ends open event streams and joins the thread.
  void stop();
  int port() const;

  /// True for 127.0.0.0/8, ::1 and "localhost".
  static bool isLoopback(const std::string& host);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace evb::server
