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
  int port = 8080;          // 0 = any free port (tests)
  std::string token;        // required (non-empty) unless host is loopback
  std::string source_root;  // repository root: assets/, web/, server/api/openapi.json
  std::size_t max_body_bytes = 64 * 1024;  // larger request bodies are refused with 413
  // Every open connection holds a server thread (an event stream for as long as it is open, a
  // keep-alive client while it waits, a slow client while it sends): the pool starts threads as
  // connections come, up to this many, and ends the extra ones after 10 s idle.
  int max_threads = 256;
  int max_event_streams_per_client = 8;  // per client address; one more is 429 too_many_streams
  int max_event_streams = 160;           // in all (a lecture hall watching one run)
  int read_timeout_s = 5;        // a request (line, headers, body) that stalls this long ends
  int keep_alive_timeout_s = 3;  // an idle keep-alive connection ends after this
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
  /// (a non-loopback host without a token) or std::runtime_error (cannot bind: "port P on HOST is
  /// in use" when another socket listens there; the port is never shared, no SO_REUSEPORT).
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
