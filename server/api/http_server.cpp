// HttpServer (see http_server.h): listening, access token, size limits, static files from web/.
#include "server/api/http_server.h"

#include <arpa/inet.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "server/api/api.h"
#include "server/api/run_manager.h"
// After Eigen (via run.h): httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen.
#include <httplib.h>

namespace evb::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Compares without an early exit, so the time taken tells nothing about the token.
bool sameSecret(const std::string& given, const std::string& expected) {
  unsigned char diff = given.size() == expected.size() ? 0 : 1;
  for (std::size_t i = 0; i < given.size(); ++i) {
    diff |= static_cast<unsigned char>(given[i] ^ expected[i % expected.size()]);
  }
  return diff == 0;
}

const char* contentType(const fs::path& file) {
  const std::string ext = file.extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json") return "application/json";
  if (ext == ".png") return "image/png";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".ico") return "image/x-icon";
  return "application/octet-stream";
}

void sendError(httplib::Response& res, int status, const std::string& code,
               const std::string& message, const std::string& where) {
  res.status = status;
  res.set_content(errorJson(code, message, where).dump(), "application/json");
}

// Serves <web_root>/<path> if it is a regular file inside web_root (after resolving symlinks).
void serveStatic(const fs::path& web_root, const httplib::Request& req, httplib::Response& res) {
  std::string path = req.path;
  if (path.empty() || path.front() != '/' || path.find('\0') != std::string::npos ||
      path.find('\\') != std::string::npos) {
    sendError(res, 400, "bad_path", "malformed path", req.path);
    return;
  }
  if (path.back() == '/') path += "index.html";
  std::stringstream segments(path.substr(1));
  for (std::string segment; std::getline(segments, segment, '/');) {
    if (segment == ".." || segment == ".") {
      sendError(res, 400, "bad_path", "'.' and '..' are not allowed in paths", req.path);
      return;
    }
  }
  std::error_code error;
  const fs::path file = fs::weakly_canonical(web_root / path.substr(1), error);
  const std::string root = web_root.string() + "/";
  if (error || file.string().compare(0, root.size(), root) != 0 ||
      !fs::is_regular_file(file, error)) {
    sendError(res, 404, "not_found", "no such file", req.path);
    return;
  }
  std::ifstream in(file, std::ios::binary);
  std::ostringstream content;
  content << in.rdbuf();
  res.set_header("Cache-Control", "no-cache");
  res.set_content(content.str(), contentType(file));
}

}  // namespace

struct HttpServer::Impl {
  HttpServerOptions options;
  std::unique_ptr<ApiContext> context;
  httplib::Server server;
  std::thread thread;
  int port = 0;
  fs::path web_root;
};

bool HttpServer::isLoopback(const std::string& host) {
  if (host == "localhost" || host == "::1") return true;
  in_addr address{};
  if (inet_pton(AF_INET, host.c_str(), &address) == 1) {
    return (ntohl(address.s_addr) >> 24) == 127;
  }
  return false;
}

HttpServer::HttpServer(HttpServerOptions options, RunManager& manager)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
  impl_->context = std::make_unique<ApiContext>(manager, impl_->options.source_root);
  std::error_code error;
  impl_->web_root = fs::weakly_canonical(fs::path(impl_->options.source_root) / "web", error);

  httplib::Server& server = impl_->server;
  const int threads = std::max(4, impl_->options.threads);
  server.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  server.set_payload_max_length(impl_->options.max_body_bytes);
  server.set_read_timeout(10, 0);
  server.set_write_timeout(10, 0);
  server.set_keep_alive_timeout(5);

  const std::string token = impl_->options.token;
  server.set_pre_routing_handler([token](const httplib::Request& req, httplib::Response& res) {
    if (token.empty() || req.path.rfind("/api", 0) != 0)
      return httplib::Server::HandlerResponse::Unhandled;
    const std::string header = req.get_header_value("Authorization");
    const std::string prefix = "Bearer ";
    if (header.rfind(prefix, 0) == 0 && sameSecret(header.substr(prefix.size()), token)) {
      return httplib::Server::HandlerResponse::Unhandled;
    }
    res.set_header("WWW-Authenticate", "Bearer realm=\"evbsort\"");
    sendError(res, 401, "unauthorized",
              header.empty() ? "this server needs 'Authorization: Bearer <token>'"
                             : "the access token is wrong",
              "Authorization");
    return httplib::Server::HandlerResponse::Handled;
  });

  registerApiRoutes(server, *impl_->context);
  const fs::path web_root = impl_->web_root;
  server.Get(".*", [web_root](const httplib::Request& req, httplib::Response& res) {
    serveStatic(web_root, req, res);
  });

  // Errors httplib answers itself (413 body too large, 400 unparsable request, 404 for other
  // methods) get the same JSON shape as ours; responses that already have a body keep it.
  server.set_error_handler(
      httplib::Server::HandlerWithResponse([](const httplib::Request& req, httplib::Response& res) {
        if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
        std::string code = "error";
        std::string message = "request failed";
        switch (res.status) {
          case 400:
            code = "bad_request";
            message = "the request could not be parsed";
            break;
          case 404:
            code = "no_route";
            message = "no endpoint " + req.method + " " + req.path;
            break;
          case 413:
            code = "payload_too_large";
            message = "the request body is too large";
            break;
          case 414:
            code = "uri_too_long";
            message = "the request URI is too long";
            break;
          default:
            message = "HTTP " + std::to_string(res.status);
            break;
        }
        sendError(res, res.status, code, message, req.path);
        return httplib::Server::HandlerResponse::Handled;
      }));
  server.set_exception_handler(
      [](const httplib::Request& req, httplib::Response& res, std::exception_ptr error) {
        std::string message = "internal error";
        try {
          if (error) std::rethrow_exception(error);
        } catch (const std::exception& e) {
          message = e.what();
        } catch (...) {
        }
        spdlog::error("{} {}: {}", req.method, req.path, message);
        sendError(res, 500, "internal", message, req.path);
      });
}

HttpServer::~HttpServer() { stop(); }

int HttpServer::start() {
  const HttpServerOptions& options = impl_->options;
  if (!isLoopback(options.host) && options.token.empty()) {
    throw std::invalid_argument("binding " + options.host +
                                " (not loopback) needs an access token: --token or EVBSORT_TOKEN");
  }
  if (impl_->web_root.empty() || !fs::is_directory(impl_->web_root)) {
    spdlog::warn("no web/ folder under {}: the page will not be served", options.source_root);
  }
  if (options.port == 0) {
    impl_->port = impl_->server.bind_to_any_port(options.host);
    if (impl_->port <= 0) throw std::runtime_error("cannot bind " + options.host);
  } else {
    if (!impl_->server.bind_to_port(options.host, options.port)) {
      throw std::runtime_error("cannot bind " + options.host + ":" + std::to_string(options.port) +
                               " (in use?)");
    }
    impl_->port = options.port;
  }
  impl_->thread = std::thread([this] { impl_->server.listen_after_bind(); });
  // listen_after_bind() returns at once if stop() came first; wait until it accepts.
  while (!impl_->server.is_running() && impl_->thread.joinable()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return impl_->port;
}

void HttpServer::stop() {
  if (!impl_) return;
  impl_->context->stopping->store(true);
  if (impl_->thread.joinable()) {
    impl_->server.stop();
    impl_->thread.join();
  }
}

int HttpServer::port() const { return impl_->port; }

}  // namespace evb::server
