// HttpServer (see http_server.h): listening, access token, size limits, static files from web/.
#include "server/api/http_server.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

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

constexpr const char* kLastResortError =
    R"({"error":{"code":"internal","message":"the answer could not be written","where":""}})";

// The error JSON; `where` and `message` often quote the request (its path), so they may be
// invalid UTF-8: dumpJson() replaces such bytes rather than throwing. Never throws: a failure
// here (no memory) still leaves a fixed JSON body.
void sendError(httplib::Response& res, int status, const std::string& code,
               const std::string& message, const std::string& where) noexcept {
  res.status = status;
  try {
    res.headers.erase("Content-Type");
    res.set_content(dumpJson(errorJson(code, message, where)), "application/json");
  } catch (...) {
    try {
      res.body = kLastResortError;
      res.headers.erase("Content-Type");
      res.headers.emplace("Content-Type", "application/json");
    } catch (...) {
    }
  }
}

// The code and message of an error httplib answers itself (413 body too large, 400 unparsable
// request, 404 for a method no route has).
std::pair<std::string, std::string> describeStatus(int status, const httplib::Request& req) {
  switch (status) {
    case 400:
      return {"bad_request", "the request could not be parsed"};
    case 404:
      return {"no_route", "no endpoint " + req.method + " " + req.path};
    case 413:
      return {"payload_too_large", "the request body is too large"};
    case 414:
      return {"uri_too_long", "the request URI is too long"};
    default:
      return {"error", "HTTP " + std::to_string(status)};
  }
}

// The connections' workers. httplib::ThreadPool has a fixed number of threads, and every open
// connection holds one (an event stream as long as it is open, a slow client while it sends):
// 48 such connections stopped the server. This pool starts a thread whenever no idle one is
// waiting (up to `max`; beyond, connections wait their turn), keeps `core` of them, and ends the
// others after 10 s idle. A task that throws (a bug: the handlers catch everything) is logged
// instead of ending the process as it would on httplib's pool.
class ElasticThreadPool final : public httplib::TaskQueue {
 public:
  ElasticThreadPool(std::size_t core, std::size_t max) : core_(core), max_(std::max(core, max)) {}
  ~ElasticThreadPool() override { shutdown(); }

  void enqueue(std::function<void()> task) override {
    std::unique_lock lock(mutex_);
    reapLocked();
    jobs_.push_back(std::move(task));
    if (jobs_.size() > idle_ && live() < max_) {
      try {
        const std::size_t id = next_id_++;
        workers_.emplace(id, std::thread([this, id] { work(id); }));
      } catch (const std::exception& error) {  // no more threads: a running worker will get it
        spdlog::warn("serve: cannot start a worker thread ({}); the connection waits",
                     error.what());
      }
    }
    wake_.notify_one();
  }

  void shutdown() override {
    std::map<std::size_t, std::thread> workers;
    {
      std::lock_guard lock(mutex_);
      shutdown_ = true;
      workers.swap(workers_);
    }
    wake_.notify_all();
    for (auto& [id, worker] : workers) worker.join();
    std::lock_guard lock(mutex_);
    exited_.clear();
  }

 private:
  std::size_t live() const {
    return workers_.size() > exited_.size() ? workers_.size() - exited_.size() : 0;
  }

  // Joins the workers that have ended (they no longer need the lock to finish).
  void reapLocked() {
    for (std::size_t id : exited_) {
      auto found = workers_.find(id);
      if (found == workers_.end()) continue;
      found->second.join();
      workers_.erase(found);
    }
    exited_.clear();
  }

  void work(std::size_t id) {
    std::unique_lock lock(mutex_);
    for (;;) {
      ++idle_;
      const bool woken = wake_.wait_for(lock, std::chrono::seconds(10),
                                        [this] { return shutdown_ || !jobs_.empty(); });
      --idle_;
      if (!jobs_.empty()) {
        std::function<void()> task = std::move(jobs_.front());
        jobs_.pop_front();
        lock.unlock();
        run(task);
        task = nullptr;  // the connection's state goes outside the lock
        lock.lock();
        continue;
      }
      if (shutdown_) break;
      if (!woken && live() > core_) break;  // idle for 10 s and above the core
    }
    if (!shutdown_) exited_.push_back(id);
  }

  static void run(const std::function<void()>& task) noexcept {
    try {
      task();
    } catch (const std::exception& error) {
      spdlog::error("serve: a connection ended with an exception: {}", error.what());
    } catch (...) {
      spdlog::error("serve: a connection ended with an unknown exception");
    }
  }

  const std::size_t core_;
  const std::size_t max_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> jobs_;
  std::map<std::size_t, std::thread> workers_;
  std::vector<std::size_t> exited_;  // ended, still to be joined
  std::size_t next_id_ = 0;
  std::size_t idle_ = 0;
  bool shutdown_ = false;
};

// Why binding host:port failed, for the message: tries the bind itself (the way the server binds,
// SO_REUSEADDR only) and reads errno.
std::string bindFailure(const std::string& host, int port) {
  const std::string where = "port " + std::to_string(port) + " on " + host;
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  if (getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found) != 0 || !found) {
    return "cannot bind " + where + ": the address does not resolve";
  }
  int error = 0;
  const int fd = ::socket(found->ai_family, found->ai_socktype, found->ai_protocol);
  if (fd < 0) {
    error = errno;
  } else {
    const int yes = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
    if (::bind(fd, found->ai_addr, found->ai_addrlen) != 0 || ::listen(fd, 1) != 0) error = errno;
    ::close(fd);
  }
  freeaddrinfo(found);
  if (error == EADDRINUSE) {
    return where +
           " is in use (another evbsort serve, or another program, listens there; "
           "choose another --port)";
  }
  if (error == EACCES) return "cannot bind " + where + ": permission denied";
  if (error == EADDRNOTAVAIL) return "cannot bind " + where + ": not an address of this machine";
  return "cannot bind " + where + (error != 0 ? std::string(": ") + std::strerror(error) : "");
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

// httplib's server with a longer accept queue: it listens with a backlog of 5, so a burst of
// connections (a page's parallel requests, slow clients) overflowed the queue and the kernel
// dropped SYNs, which clients retry only after 1 s, then 3 s. listen() again raises it.
class BacklogServer : public httplib::Server {
 public:
  void raiseBacklog() {
    if (svr_sock_ != INVALID_SOCKET && ::listen(svr_sock_, SOMAXCONN) != 0) {
      spdlog::warn("serve: cannot lengthen the accept queue: {}", std::strerror(errno));
    }
  }
};

}  // namespace

struct HttpServer::Impl {
  HttpServerOptions options;
  std::unique_ptr<ApiContext> context;
  BacklogServer server;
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
  const HttpServerOptions& config = impl_->options;
  const std::size_t max_threads = static_cast<std::size_t>(std::max(8, config.max_threads));
  server.new_task_queue = [max_threads] { return new ElasticThreadPool(8, max_threads); };
  impl_->context->streams =
      StreamSlots(config.max_event_streams_per_client, config.max_event_streams);
  server.set_payload_max_length(config.max_body_bytes);
  server.set_read_timeout(std::max(1, config.read_timeout_s), 0);
  server.set_write_timeout(10, 0);
  server.set_keep_alive_timeout(std::max(1, config.keep_alive_timeout_s));
  // httplib's default also sets SO_REUSEPORT, with which a second server on a port in use starts
  // and shares it (the kernel deals the connections out between the two). SO_REUSEADDR alone
  // still allows a restart while old connections linger in TIME_WAIT.
  server.set_socket_options([](socket_t sock) {
    const int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });

  const std::string token = config.token;
  server.set_pre_routing_handler([token](const httplib::Request& req, httplib::Response& res) {
    // A request with neither Content-Length nor Transfer-Encoding has no body (RFC 9112 6.3), but
    // httplib reads POST/PUT/PATCH bodies until the client closes: `curl -X POST` waited for the
    // read timeout, then got 400. Say so to httplib, which reads the body after this handler (the
    // Request is httplib's own non-const object; only the handlers see it const).
    if ((req.method == "POST" || req.method == "PUT" || req.method == "PATCH") &&
        !req.has_header("Content-Length") && !req.has_header("Transfer-Encoding")) {
      const_cast<httplib::Request&>(req).set_header("Content-Length", "0");
    }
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
    try {
      serveStatic(web_root, req, res);
    } catch (const std::exception& error) {
      sendError(res, 500, "internal", error.what(), req.path);
    }
  });
  // Static files are read-only: other methods are 405 at once (PUT and PATCH used to be 404,
  // and without Content-Length only after the read timeout).
  const httplib::Server::Handler read_only = [](const httplib::Request& req,
                                                httplib::Response& res) {
    res.set_header("Allow", "GET");
    sendError(res, 405, "method_not_allowed",
              req.method + " is not allowed on " + req.path + " (allowed: GET)", req.path);
  };
  server.Post(".*", read_only);
  server.Put(".*", read_only);
  server.Patch(".*", read_only);
  server.Delete(".*", read_only);

  // Errors httplib answers itself (413 body too large, 400 unparsable request, 404 for an
  // unknown method) get the same JSON shape as ours; responses that already have a body keep it.
  // httplib calls the error handler outside its try block and the exception handler inside its
  // catch block: what either throws ends the process, so neither may throw.
  server.set_error_handler(httplib::Server::HandlerWithResponse(
      [](const httplib::Request& req, httplib::Response& res) noexcept {
        if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
        try {
          const auto [code, message] = describeStatus(res.status, req);
          sendError(res, res.status, code, message, req.path);
        } catch (...) {
          sendError(res, res.status, "error", "request failed", "");
        }
        return httplib::Server::HandlerResponse::Handled;
      }));
  server.set_exception_handler(
      [](const httplib::Request& req, httplib::Response& res, std::exception_ptr error) noexcept {
        try {
          std::string message = "internal error";
          try {
            if (error) std::rethrow_exception(error);
          } catch (const std::exception& e) {
            message = e.what();
          } catch (...) {
          }
          spdlog::error("{} {}: {}", req.method, req.path, message);
          sendError(res, 500, "internal", message, req.path);
        } catch (...) {
          sendError(res, 500, "internal", "internal error", "");
        }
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
      throw std::runtime_error(bindFailure(options.host, options.port));
    }
    impl_->port = options.port;
  }
  impl_->server.raiseBacklog();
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
