// The /api routes (docs/api.md) on a cpp-httplib server. Handlers read published
// snapshots and post commands to runs; every failure becomes a JSON error with code and where.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <thread>

#include "server/api/api.h"
#include "server/api/run_manager.h"
// After Eigen (via run.h): httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen.
#include <httplib.h>

#include "bt/error.h"
#include "server/mission/groot2_publisher.h"
#include "server/store/trial_statistics.h"
#include "sim/robot_model.h"
#include "sim/scenario_error.h"

namespace evb::server {
namespace {

using nlohmann::json;

void sendJson(httplib::Response& res, const json& body, int status = 200) {
  res.status = status;
  res.set_header("Cache-Control", "no-store");
  res.headers.erase("Content-Type");  // an answer begun before an exception has one already
  res.set_content(dumpJson(body), "application/json");
}

void sendError(httplib::Response& res, int status, const std::string& code,
               const std::string& message, const std::string& where) {
  sendJson(res, errorJson(code, message, where), status);
}

void sendPng(httplib::Response& res, const std::string& png) {
  res.status = 200;
  res.set_header("Cache-Control", "no-store");
  res.set_content(png, "image/png");
}

void sendPng(httplib::Response& res, const std::vector<std::uint8_t>& png) {
  sendPng(res, std::string(png.begin(), png.end()));
}

using Handler = std::function<void(const httplib::Request&, httplib::Response&)>;

// Runs a handler and turns its exceptions into the JSON errors the contract promises.
void runHandler(const Handler& handler, const httplib::Request& req, httplib::Response& res) {
  try {
    handler(req, res);
  } catch (const ApiError& error) {
    sendError(res, error.status, error.code, error.what(), error.where);
  } catch (const RunLimitError& error) {
    sendError(res, 409, "too_many_runs", error.what(), req.path);
  } catch (const RunStateError& error) {
    sendError(res, 409, "conflict", error.what(), req.path);
  } catch (const UnknownNodeError& error) {
    sendError(res, 404, "unknown_node", error.what(), req.path);
  } catch (const mission::Groot2PortError& error) {
    sendError(res, 409, "groot2_port_in_use", error.what(), req.path);
  } catch (const sim::ScenarioError& error) {
    sendError(res, 422, "bad_scenario", error.what(), error.file() + "#" + error.where());
  } catch (const bt::BtError& error) {
    // The scenario's tree does not load (an asset problem, like a bad scenario file).
    sendError(res, 422, "bad_tree", error.what(), req.path);
  } catch (const std::invalid_argument& error) {
    sendError(res, 422, "invalid_value", error.what(), req.path);
  } catch (const std::exception& error) {
    spdlog::error("{} {}: {}", req.method, req.path, error.what());
    sendError(res, 500, "internal", error.what(), req.path);
  }
}

// Every route's handler: nothing thrown gets out, not even while writing an error (the last
// resort is a fixed 500 body), so one request cannot take the server down.
Handler guarded(Handler handler) {
  return [handler = std::move(handler)](const httplib::Request& req, httplib::Response& res) {
    try {
      runHandler(handler, req, res);
    } catch (...) {
      res.status = 500;
      res.headers.erase("Content-Type");
      res.body =
          R"({"error":{"code":"internal","message":"the answer could not be written","where":""}})";
      res.set_header("Content-Type", "application/json");
    }
  };
}

std::string runPath(const std::string& id) { return "/api/runs/" + id; }

bool isActive(RunStatus status) {
  return status == RunStatus::kCreated || status == RunStatus::kRunning ||
         status == RunStatus::kPaused;
}

// The run held in memory, else 409 for a run known only to the store, else 404.
std::shared_ptr<LiveRun> requireLive(RunManager& manager, const std::string& id) {
  if (std::shared_ptr<LiveRun> live_run = manager.live(id)) return live_run;
  if (manager.store().run(id)) {
    throw ApiError(409, "run_not_live",
                   "run " + id + " has ended and its live data are gone; its report remains",
                   runPath(id));
  }
  throw ApiError(404, "unknown_run", "no run with id '" + id + "'", runPath(id));
}

void requireKnown(RunManager& manager, const std::string& id) {
  if (!manager.live(id) && !manager.store().run(id)) {
    throw ApiError(404, "unknown_run", "no run with id '" + id + "'", runPath(id));
  }
}

std::shared_ptr<const RunSnapshot> requireSnapshot(const LiveRun& live_run) {
  std::shared_ptr<const RunSnapshot> snapshot = live_run.run->snapshot();
  if (!snapshot) {
    throw ApiError(404, "no_snapshot", "run " + live_run.id + " has not published a state yet",
                   runPath(live_run.id));
  }
  return snapshot;
}

void requireActive(const LiveRun& live_run, const std::string& action) {
  std::shared_ptr<const RunSnapshot> snapshot = live_run.run->snapshot();
  if (live_run.finalized || (snapshot && !isActive(snapshot->status))) {
    throw ApiError(409, "run_ended",
                   "cannot " + action + " run " + live_run.id + ": it has ended (" +
                       (snapshot ? toString(snapshot->status) : "ended") + ")",
                   runPath(live_run.id));
  }
}

OperatorRequest requirePending(const LiveRun& live_run) {
  std::optional<OperatorRequest> request = live_run.run->pendingOperatorRequest();
  if (!request) {
    throw ApiError(409, "no_request", "run " + live_run.id + " has no pending operator request",
                   runPath(live_run.id) + "/operator");
  }
  return *request;
}

std::string readFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The libraries the page imports, served from web/node_modules as npm installed them (never copied
// into the repository): per package, only the folders the page's modules import from.
struct PackageFolders {
  const char* package;
  std::vector<std::string> folders;
};
const std::vector<PackageFolders>& vendorPackages() {
  static const std::vector<PackageFolders> packages = {
      {"three", {"build/", "examples/jsm/"}}, {"urdf-loader", {"src/"}}, {"uplot", {"dist/"}}};
  return packages;
}

const char* fileContentType(const std::string& extension) {
  static const std::map<std::string, const char*> types = {
      {".js", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".urdf", "application/xml"},
      {".stl", "model/stl"},
      {".dae", "model/vnd.collada+xml"},
      {".obj", "model/obj"},
      {".png", "image/png"}};
  auto found = types.find(extension);
  return found == types.end() ? nullptr : found->second;
}

// Sends <root>/<relative> when it is a regular file inside root (after resolving symlinks) with
// one of the types above; 400 for '.' or '..' segments, 404 otherwise. An ETag of size and time of
// change lets the browser keep its copy of a megabyte of three.js across page loads.
void sendFileUnder(const std::filesystem::path& root, const std::string& relative,
                   const httplib::Request& req, httplib::Response& res) {
  namespace fs = std::filesystem;
  if (relative.empty() || relative.find('\0') != std::string::npos ||
      relative.find('\\') != std::string::npos) {
    throw ApiError(400, "bad_path", "malformed path", req.path);
  }
  std::stringstream segments(relative);
  for (std::string segment; std::getline(segments, segment, '/');) {
    if (segment == "." || segment == ".." || segment.empty()) {
      throw ApiError(400, "bad_path", "empty, '.' and '..' segments are not allowed in paths",
                     req.path);
    }
  }
  std::error_code error;
  const fs::path canonical_root = fs::weakly_canonical(root, error);
  const fs::path file = fs::weakly_canonical(root / relative, error);
  const std::string prefix = canonical_root.string() + "/";
  const char* type = fileContentType(file.extension().string());
  if (error || type == nullptr || file.string().compare(0, prefix.size(), prefix) != 0 ||
      !fs::is_regular_file(file, error)) {
    throw ApiError(404, "not_found", "no such file", req.path);
  }
  const auto size = fs::file_size(file, error);
  const auto changed = fs::last_write_time(file, error).time_since_epoch().count();
  const std::string etag = "\"" + std::to_string(size) + "-" + std::to_string(changed) + "\"";
  res.set_header("Cache-Control", "no-cache");
  res.set_header("ETag", etag);
  if (req.get_header_value("If-None-Match") == etag) {
    res.status = 304;
    return;
  }
  const std::string content = readFile(file);
  if (content.empty() && size > 0)
    throw ApiError(404, "not_found", "cannot read the file", req.path);
  res.status = 200;
  res.set_content(content, type);
}

json runJson(RunManager& manager, const std::string& id) {
  std::optional<StoredRun> info = manager.info(id);
  if (!info) throw ApiError(404, "unknown_run", "no run with id '" + id + "'", runPath(id));
  json out = storedRunJson(*info);
  std::shared_ptr<LiveRun> live_run = manager.live(id);
  out["live"] = live_run != nullptr;
  // Where Groot2 monitors the run (docs/bt.md), while the server holds it.
  out["groot2_port"] = live_run && live_run->run->config().groot2_port
                           ? json(*live_run->run->config().groot2_port)
                           : json(nullptr);
  if (live_run) {
    if (std::shared_ptr<const RunSnapshot> snapshot = live_run->run->snapshot()) {
      out["current_node"] = snapshot->current_node;
      out["operator_time_s"] = snapshot->operator_time_s;
      out["realtime_factor_measured"] = snapshot->realtime_factor_measured;
      out["progress"] = snapshot->parts_total > 0
                            ? static_cast<double>(snapshot->parts_placed) / snapshot->parts_total
                            : 0.0;
    }
    // Asking the run thread is only worth it (and only safe) while the run goes on.
    std::shared_ptr<const RunSnapshot> snapshot = live_run->run->snapshot();
    out["operator_pending"] = !live_run->finalized && snapshot && isActive(snapshot->status) &&
                              live_run->run->pendingOperatorRequest().has_value();
  }
  return out;
}

// One event as an SSE message.
std::string sseMessage(const RunEvent& event) {
  std::string data = event.json.empty() ? "{}" : event.json;
  // A payload is one JSON line; guard anyway against newlines that would split the message.
  for (char& c : data) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  std::ostringstream out;
  out << "id: " << event.sequence << "\nevent: " << event.type
      << "\ndata: {\"seq\":" << event.sequence << ",\"sim_time_s\":" << event.sim_time_s
      << ",\"type\":\"" << event.type << "\",\"data\":" << data << "}\n\n";
  return out.str();
}

}  // namespace

StreamSlots::StreamSlots(int per_client, int total)
    : per_client_(std::max(1, per_client)), total_(std::max(1, total)) {}

std::shared_ptr<void> StreamSlots::acquire(const std::string& client, std::string& reason) {
  std::lock_guard lock(state_->mutex);
  int& mine = state_->open[client];
  if (mine >= per_client_) {
    reason = "this client (" + client + ") has " + std::to_string(mine) +
             " event streams open, the most one address may hold; close one first";
    return nullptr;
  }
  if (state_->open_total >= total_) {
    reason = "the server has " + std::to_string(state_->open_total) +
             " event streams open, the most it serves at once";
    if (mine == 0) state_->open.erase(client);
    return nullptr;
  }
  ++mine;
  ++state_->open_total;
  // Gives the place back, whichever thread drops the handle's last copy.
  struct Slot {
    Slot(std::shared_ptr<State> slot_state, std::string slot_client)
        : state(std::move(slot_state)), client(std::move(slot_client)) {}
    Slot(const Slot&) = delete;
    Slot& operator=(const Slot&) = delete;
    std::shared_ptr<State> state;
    std::string client;
    ~Slot() {
      std::lock_guard release_lock(state->mutex);
      auto found = state->open.find(client);
      if (found != state->open.end() && --found->second <= 0) state->open.erase(found);
      --state->open_total;
    }
  };
  return std::make_shared<Slot>(state_, client);
}

json robotFigures(const sim::RobotModel& robot) {
  const sim::CameraSpec& camera = robot.camera();
  const sim::CameraIntrinsics& k = camera.intrinsics;
  const std::string urdf = std::filesystem::path(robot.urdfPath()).filename().string();
  return json{{"footprint_m", {robot.footprint_m().x(), robot.footprint_m().y()}},
              {"urdf_url", "/robot/" + (urdf.empty() ? std::string("kmr_iiwa.urdf") : urdf)},
              {"tool_frame", robot.gripper().tool_frame},
              {"arm_joints", robot.armJoints()},
              {"camera",
               {{"frame", camera.frame},
                {"width", k.width},
                {"height", k.height},
                {"fx", k.fx},
                {"fy", k.fy},
                {"cx", k.cx},
                {"cy", k.cy},
                {"min_depth_m", k.min_depth_m},
                {"max_depth_m", k.max_depth_m},
                {"depth_noise_coeff", camera.depth_noise_coeff},
                {"rate_hz", camera.rate_hz}}}};
}

json loadRobotFigures(const std::string& source_root) {
  const std::string path =
      (std::filesystem::path(source_root) / "assets" / "robot" / "kmr_iiwa.json").string();
  try {
    return robotFigures(sim::RobotModel::load(path));
  } catch (const sim::ScenarioError& error) {
    // The page can still draw the nominal robot; runs will report the broken file themselves.
    spdlog::warn("the robot description cannot be read ({}); the page uses the nominal figures",
                 error.what());
    return robotFigures(sim::RobotModel{});
  }
}

// The tree's debugging: breakpoints, a step, a node's ports and blackboard, a tree reload.
void registerTreeDebugRoutes(httplib::Server& server, RunManager& manager) {
  const auto breakpointsJson = [](const Run& run) {
    json list = json::array();
    for (const BreakpointNode& node : run.breakpoints()) list.push_back(breakpointNodeJson(node));
    std::shared_ptr<const RunSnapshot> snapshot = run.snapshot();
    return json{
        {"breakpoints", list},
        {"hit", snapshot && snapshot->breakpoint_hit ? breakpointHitJson(*snapshot->breakpoint_hit)
                                                     : json()}};
  };
  server.Get(
      R"(/api/runs/([^/]+)/breakpoints)",
      guarded([&manager, breakpointsJson](const httplib::Request& req, httplib::Response& res) {
        std::shared_ptr<LiveRun> live_run = requireLive(manager, req.matches[1]);
        sendJson(res, breakpointsJson(*live_run->run));
      }));
  // {"node": "<uid, path, name or type>"}: every node it names gets a breakpoint.
  server.Post(
      R"(/api/runs/([^/]+)/breakpoints)",
      guarded([&manager, breakpointsJson](const httplib::Request& req, httplib::Response& res) {
        std::shared_ptr<LiveRun> live_run = requireLive(manager, req.matches[1]);
        const json body = parseBodyObject(req.body, {"node"});
        const std::optional<std::string> node = stringField(body, "node");
        if (!node || node->empty()) {
          throw ApiError(400, "missing_field", "'node' (a uid, path, name or type) is required",
                         "node");
        }
        requireActive(*live_run, "set a breakpoint on");
        json out = breakpointsJson(*live_run->run);
        out["added"] = json::array();
        for (const BreakpointNode& added : live_run->run->addBreakpoint(*node)) {
          out["added"].push_back(breakpointNodeJson(added));
        }
        out["breakpoints"] = breakpointsJson(*live_run->run)["breakpoints"];
        sendJson(res, out, 201);
      }));
  // DELETE .../breakpoints/all, or /<uid, name or type> (a path has slashes: use its uid).
  server.Delete(
      R"(/api/runs/([^/]+)/breakpoints/([^/]+))",
      guarded([&manager, breakpointsJson](const httplib::Request& req, httplib::Response& res) {
        std::shared_ptr<LiveRun> live_run = requireLive(manager, req.matches[1]);
        const std::string node = req.matches[2];  // httplib has decoded the path
        if (node == "all") {
          live_run->run->clearBreakpoints();
        } else if (live_run->run->removeBreakpoint(node) == 0) {
          throw ApiError(404, "no_breakpoint", "no breakpoint is set on '" + node + "'", req.path);
        }
        sendJson(res, breakpointsJson(*live_run->run));
      }));
  server.Get(R"(/api/runs/([^/]+)/tree/xml)",
             guarded([&manager](const httplib::Request& req, httplib::Response& res) {
               std::shared_ptr<LiveRun> live_run = requireLive(manager, req.matches[1]);
               res.set_header("Cache-Control", "no-store");
               res.set_content(live_run->run->treeXml(), "application/xml");
             }));
  server.Get(R"(/api/runs/([^/]+)/tree/nodes/([^/]+))",
             guarded([&manager](const httplib::Request& req, httplib::Response& res) {
               std::shared_ptr<LiveRun> live_run = requireLive(manager, req.matches[1]);
               const std::string text = req.matches[2];
               if (text.empty() || text.size() > 5 ||
                   text.find_first_not_of("0123456789") != std::string::npos) {
                 throw ApiError(400, "wrong_type", "a node is named by its uid (an integer)",
                                req.path);
               }
               sendJson(res, nodeDetailsJson(live_run->run->nodeDetails(std::stoi(text))));
             }));
  // A new tree: the XML as the body (application/xml, text/xml or text/plain) or {"xml": ...}.
  server.Post(
      R"(/api/runs/([^/]+)/tree)",
      guarded([&manager](const httplib::Request& req, httplib::Response& res) {
        std::shared_ptr<LiveRun> live_run = requireLive(manager, req.matches[1]);
        std::string xml = req.body;
        if (req.get_header_value("Content-Type").starts_with("application/json")) {
          const json body = parseBodyObject(req.body, {"xml"});
          xml = stringField(body, "xml").value_or("");
        }
        if (xml.find_first_not_of(" \t\r\n") == std::string::npos) {
          throw ApiError(400, "missing_field", "the body holds no tree XML", "xml");
        }
        requireActive(*live_run, "reload the tree of");
        try {
          const int version = live_run->run->reloadTree(xml);
          const bool active = live_run->run->treeVersions().back().version == version;
          sendJson(res,
                   {{"version", version},
                    {"status", active ? "active" : "pending"},
                    {"takes_over", active ? "now (the run had not ticked its tree yet)"
                                          : "at the next part placed or given up"}},
                   202);
        } catch (const bt::BtError& error) {
          // Every problem with its line, so that an editor can point at them.
          json problems = json::array();
          for (const bt::Diagnostic& problem : error.diagnostics()) {
            problems.push_back(
                {{"line", problem.line}, {"node", problem.node}, {"message", problem.message}});
          }
          const int line = error.diagnostics().empty() ? 0 : error.diagnostics().front().line;
          json body = errorJson("bad_tree", std::string("the tree was not loaded: ") + error.what(),
                                line > 0 ? "line " + std::to_string(line) : "xml");
          body["error"]["diagnostics"] = problems;
          sendJson(res, body, 422);
        }
      }));
}

void registerApiRoutes(httplib::Server& server, ApiContext& context) {
  RunManager& manager = context.manager;
  ApiContext* ctx = &context;

  server.Get("/api/health", guarded([ctx](const httplib::Request&, httplib::Response& res) {
               int live = 0;
               for (const StoredRun& run : ctx->manager.list(50)) {
                 if (run.status == "running" || run.status == "paused" || run.status == "created") {
                   ++live;
                 }
               }
               sendJson(res, {{"status", "ok"},
                              {"service", "evbsort"},
                              {"active_runs", live},
                              {"store", ctx->manager.store().path()}});
             }));

  // The grouped statistics of `evbsort report` over every ended trial of the server's store.
  server.Get("/api/report", guarded([ctx](const httplib::Request& req, httplib::Response& res) {
               const std::vector<std::string> by = splitGroupFields(
                   req.has_param("by") ? req.get_param_value("by") : "scenario,operator");
               std::vector<GroupStatistics> groups;
               try {
                 groups = trialStatistics(ctx->manager.store(), by);
               } catch (const std::invalid_argument& error) {
                 throw ApiError(400, "invalid_value", error.what(), "?by");
               }
               int trials = 0;
               for (const GroupStatistics& g : groups) trials += g.trials;
               sendJson(res, {{"by", by},
                              {"fields", groupFields()},
                              {"trials", trials},
                              {"groups", groupStatisticsJson(groups)}});
             }));

  server.Get("/api/scenarios", guarded([ctx](const httplib::Request&, httplib::Response& res) {
               sendJson(res, {{"scenarios", listScenarios(ctx->source_root)}});
             }));

  server.Get("/api/openapi.json", guarded([ctx](const httplib::Request&, httplib::Response& res) {
               const std::string text = readFile(std::filesystem::path(ctx->source_root) /
                                                 "server" / "api" / "openapi.json");
               if (text.empty()) {
                 throw ApiError(404, "no_openapi", "server/api/openapi.json is missing",
                                "/api/openapi.json");
               }
               res.set_content(text, "application/json");
             }));

  server.Post("/api/runs", guarded([ctx](const httplib::Request& req, httplib::Response& res) {
                RunConfig config =
                    parseRunConfig(req.body, scenarioNames(ctx->source_root), ctx->source_root);
                const std::string id = ctx->manager.create(std::move(config));
                res.set_header("Location", runPath(id));
                sendJson(res, {{"id", id}, {"url", runPath(id)}}, 201);
              }));

  server.Get(
      "/api/runs", guarded([&manager](const httplib::Request& req, httplib::Response& res) {
        int limit = 200;
        if (req.has_param("limit")) {
          const std::string text = req.get_param_value("limit");
          if (text.empty() || text.size() > 4 ||
              text.find_first_not_of("0123456789") != std::string::npos || std::stoi(text) < 1) {
            throw ApiError(400, "wrong_type", "'limit' must be an integer in [1, 1000]", "?limit");
          }
          limit = std::min(std::stoi(text), 1000);
        }
        json runs = json::array();
        for (const StoredRun& run : manager.list(limit)) {
          json item = storedRunJson(run);
          item["live"] = manager.live(run.id) != nullptr;
          runs.push_back(item);
        }
        sendJson(res, {{"runs", runs}});
      }));

  server.Get(R"(/api/runs/([^/]+))",
             guarded([&manager](const httplib::Request& req, httplib::Response& res) {
               sendJson(res, runJson(manager, req.matches[1]));
             }));

  server.Post(R"(/api/runs/([^/]+)/step)",
              guarded([&manager](const httplib::Request& req, httplib::Response& res) {
                const std::string id = req.matches[1];
                std::shared_ptr<LiveRun> live_run = requireLive(manager, id);
                parseBodyObject(req.body, {}, true);
                requireActive(*live_run, "step");
                // It pauses again at the next node that starts, which may take any time.
                live_run->run->step();
                sendJson(res, runJson(manager, id));
              }));

  server.Post(R"(/api/runs/([^/]+)/(pause|resume|stop))",
              guarded([&manager](const httplib::Request& req, httplib::Response& res) {
                const std::string id = req.matches[1];
                const std::string action = req.matches[2];
                std::shared_ptr<LiveRun> live_run = requireLive(manager, id);
                parseBodyObject(req.body, {}, true);
                requireActive(*live_run, action);
                if (action == "pause") {
                  live_run->run->pause();
                } else if (action == "resume") {
                  live_run->run->resume();
                } else {
                  live_run->run->stop();
                }
                // The run thread takes the command at its next tick: answer with the new status
                // (waiting at most 2 s for it).
                const auto done = [&] {
                  std::shared_ptr<const RunSnapshot> snapshot = live_run->run->snapshot();
                  if (!snapshot) return false;
                  if (action == "pause") return snapshot->status == RunStatus::kPaused;
                  if (action == "resume") return snapshot->status != RunStatus::kPaused;
                  return !isActive(snapshot->status);
                };
                const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
                while (!done() && std::chrono::steady_clock::now() < deadline) {
                  std::this_thread::sleep_for(std::chrono::milliseconds(10));
                }
                sendJson(res, runJson(manager, id));
              }));

  server.Get(R"(/api/runs/([^/]+)/report)",
             guarded([&manager](const httplib::Request& req, httplib::Response& res) {
               const std::string id = req.matches[1];
               requireKnown(manager, id);
               std::shared_ptr<LiveRun> live_run = manager.live(id);
               std::string report;
               if (live_run && !live_run->finalized) {
                 report = live_run->run->reportJson();
                 if (!json::parse(report, nullptr, false).contains("summary")) {
                   report = summarizeReport(report);
                 }
               } else {
                 report = manager.store().runReport(id).value_or("{}");
               }
               res.set_header("Cache-Control", "no-store");
               res.set_content(report, "application/json");
             }));

  server.Get(R"(/api/runs/([^/]+)/(camera|depth)\.png)",
             guarded([&manager](const httplib::Request& req, httplib::Response& res) {
               std::shared_ptr<LiveRun> live_run = requireLive(manager, req.matches[1]);
               const bool depth = req.matches[2] == "depth";
               if (!depth && req.has_param("overlay") && req.get_param_value("overlay") != "0") {
                 std::optional<TrackingOutcome> outcome = live_run->outcome();
                 if (!outcome || outcome->overlay_png.empty()) {
                   throw ApiError(404, "no_overlay", "no tracking outcome to overlay yet",
                                  "?overlay");
                 }
                 sendPng(res, outcome->overlay_png);
                 return;
               }
               std::shared_ptr<const CameraImage> image = live_run->run->camera();
               if (!image) {
                 throw ApiError(404, "no_frame", "no camera frame yet", req.path);
               }
               res.set_header("X-Frame-Number", std::to_string(image->frame_number));
               res.set_header("X-Sim-Time-S", std::to_string(image->time_s));
               sendPng(res, depth ? image->depth_png : image->rgb_png);
             }));

  server.Get(R"(/api/runs/([^/]+)/map\.png)",
             guarded([ctx](const httplib::Request& req, httplib::Response& res) {
               std::shared_ptr<LiveRun> live_run = requireLive(ctx->manager, req.matches[1]);
               sendPng(res, sceneView(*ctx, live_run->run->config().scenario)->map_png);
             }));

  server.Get(R"(/api/runs/([^/]+)/map)",
             guarded([ctx](const httplib::Request& req, httplib::Response& res) {
               std::shared_ptr<LiveRun> live_run = requireLive(ctx->manager, req.matches[1]);
               json info = sceneView(*ctx, live_run->run->config().scenario)->info;
               info["footprint_m"] = ctx->robot["footprint_m"];
               sendJson(res, info);
             }));

  server.Get(R"(/api/runs/([^/]+)/scene)",
             guarded([ctx](const httplib::Request& req, httplib::Response& res) {
               std::shared_ptr<LiveRun> live_run = requireLive(ctx->manager, req.matches[1]);
               json scene = sceneView(*ctx, live_run->run->config().scenario)->scene3d;
               scene["robot"] = ctx->robot;
               sendJson(res, scene);
             }));

  server.Get(R"(/api/runs/([^/]+)/state)",
             guarded([&manager](const httplib::Request& req, httplib::Response& res) {
               std::shared_ptr<LiveRun> live_run = requireLive(manager, req.matches[1]);
               requireSnapshot(*live_run);
               res.set_header("Cache-Control", "no-store");
               res.set_content(*live_run->stateText(), "application/json");
             }));

  server.Get(R"(/api/runs/([^/]+)/tree)",
             guarded([&manager](const httplib::Request& req, httplib::Response& res) {
               std::shared_ptr<LiveRun> live_run = requireLive(manager, req.matches[1]);
               sendJson(res, treeJson(*requireSnapshot(*live_run)));
             }));
  registerTreeDebugRoutes(server, manager);

  server.Get(
      R"(/api/runs/([^/]+)/events)",
      guarded([ctx](const httplib::Request& req, httplib::Response& res) {
        std::shared_ptr<LiveRun> live_run = requireLive(ctx->manager, req.matches[1]);
        // Resume after Last-Event-ID (the browser's reconnect) or ?after=N; by default
        // replay the last 200 events so a new page sees what just happened.
        std::uint64_t after = live_run->hub.lastSequence();
        after = after > 200 ? after - 200 : 0;
        std::string resume = req.get_header_value("Last-Event-ID");
        if (req.has_param("after")) resume = req.get_param_value("after");
        if (!resume.empty()) {
          if (resume.size() > 18 || resume.find_first_not_of("0123456789") != std::string::npos) {
            throw ApiError(400, "wrong_type",
                           "the event id to resume after must be an "
                           "unsigned integer",
                           "?after");
          }
          after = std::stoull(resume);
        }
        // Each open stream holds a server thread: cap them per client address and in all.
        std::string refusal;
        std::shared_ptr<void> slot = ctx->streams.acquire(req.remote_addr, refusal);
        if (!slot) {
          res.set_header("Retry-After", "5");
          throw ApiError(429, "too_many_streams", refusal, req.path);
        }
        res.set_header("Cache-Control", "no-store");
        res.set_header("X-Accel-Buffering", "no");
        auto stopping = ctx->stopping;
        auto last_write = std::make_shared<std::chrono::steady_clock::time_point>(
            std::chrono::steady_clock::now());
        auto cursor = std::make_shared<std::uint64_t>(after);
        res.set_chunked_content_provider(
            "text/event-stream",
            [live_run, stopping, cursor, last_write, slot](std::size_t, httplib::DataSink& sink) {
              if (stopping->load() || !sink.is_writable()) {
                sink.done();
                return true;
              }
              bool closed = false;
              const std::vector<RunEvent> events =
                  live_run->hub.waitAfter(*cursor, std::chrono::milliseconds(500), closed);
              std::string chunk;
              for (const RunEvent& event : events) {
                chunk += sseMessage(event);
                *cursor = event.sequence;
              }
              const auto now = std::chrono::steady_clock::now();
              if (chunk.empty() && now - *last_write > std::chrono::seconds(10)) {
                chunk = ": keep-alive\n\n";  // finds closed connections, keeps proxies open
              }
              if (!chunk.empty()) {
                if (!sink.write(chunk.data(), chunk.size())) return false;
                *last_write = now;
              }
              if (closed) sink.done();
              return true;
            });
      }));

  server.Get(
      R"(/api/runs/([^/]+)/operator)",
      guarded([&manager](const httplib::Request& req, httplib::Response& res) {
        const std::string id = req.matches[1];
        std::shared_ptr<LiveRun> live_run = requireLive(manager, id);
        std::optional<OperatorRequest> request = live_run->run->pendingOperatorRequest();
        if (request && request->proposed) {
          // The robot's own proposal is what the person accepts or corrects: show it as the
          // request's outcome, with its overlay.
          if (std::optional<TrackingOutcome> proposal = live_run->run->operatorProposal()) {
            live_run->setOutcome(std::move(*proposal));
          }
        }
        json out = request ? operatorRequestJson(*request, runPath(id)) : json{{"pending", false}};
        if (std::optional<TrackingOutcome> outcome = live_run->outcome()) {
          out["last_outcome"] = trackingOutcomeJson(*outcome, runPath(id));
        }
        sendJson(res, out);
      }));

  server.Get(R"(/api/runs/([^/]+)/operator/picture\.png)",
             guarded([&manager](const httplib::Request& req, httplib::Response& res) {
               std::shared_ptr<LiveRun> live_run = requireLive(manager, req.matches[1]);
               const OperatorRequest request = requirePending(*live_run);
               const std::string picture = live_run->run->operatorPicture(request);
               if (picture.empty()) {
                 throw ApiError(404, "no_picture", "the request carries no class picture",
                                req.path);
               }
               sendPng(res, picture);
             }));

  server.Get(R"(/api/runs/([^/]+)/operator/overlay\.png)",
             guarded([&manager](const httplib::Request& req, httplib::Response& res) {
               std::shared_ptr<LiveRun> live_run = requireLive(manager, req.matches[1]);
               std::optional<TrackingOutcome> outcome = live_run->outcome();
               if (!outcome || outcome->overlay_png.empty()) {
                 throw ApiError(404, "no_overlay", "no tracking outcome yet", req.path);
               }
               sendPng(res, outcome->overlay_png);
             }));

  server.Post(
      R"(/api/runs/([^/]+)/operator/points)",
      guarded([ctx](const httplib::Request& req, httplib::Response& res) {
        const std::string id = req.matches[1];
        std::shared_ptr<LiveRun> live_run = requireLive(ctx->manager, id);
        requireActive(*live_run, "answer the operator request of");
        const json& camera = ctx->robot["camera"];
        const int width = camera.value("width", 640);
        const int height = camera.value("height", 480);
        // Parse before looking at the request: a malformed body is 400 whatever the state.
        std::optional<OperatorRequest> pending = live_run->run->pendingOperatorRequest();
        const OperatorPoints clicks = parseOperatorPoints(req.body, width, height, kAnyPointCount);
        if (!pending) requirePending(*live_run);
        if (clicks.frame_number != pending->frame_number) {
          throw ApiError(409, "stale_frame",
                         "the clicks refer to frame " + std::to_string(clicks.frame_number) +
                             " but the request is for frame " +
                             std::to_string(pending->frame_number),
                         "/frame");
        }
        if (clicks.points.size() != pending->point_labels.size()) {
          throw ApiError(422, "wrong_point_count",
                         "the request asks for " + std::to_string(pending->point_labels.size()) +
                             " points, got " + std::to_string(clicks.points.size()),
                         "/points");
        }
        TrackingOutcome outcome =
            live_run->run->submitOperatorPoints(clicks.frame_number, clicks.points);
        live_run->setOutcome(outcome);
        json body = trackingOutcomeJson(outcome, runPath(id));
        if (outcome.accepted) {
          sendJson(res, body);
        } else {
          json error = errorJson("rejected", outcome.rejection_reason, "/points");
          error["outcome"] = body;
          sendJson(res, error, 422);
        }
      }));

  server.Post(R"(/api/runs/([^/]+)/operator/accept)",
              guarded([&manager](const httplib::Request& req, httplib::Response& res) {
                const std::string id = req.matches[1];
                std::shared_ptr<LiveRun> live_run = requireLive(manager, id);
                parseBodyObject(req.body, {}, true);
                requirePending(*live_run);
                std::optional<TrackingOutcome> outcome = live_run->outcome();
                if (!outcome || !outcome->accepted) {
                  throw ApiError(409, "nothing_to_accept",
                                 "no tracking outcome that passed the quality gate to accept; "
                                 "submit points first",
                                 runPath(id) + "/operator/accept");
                }
                live_run->run->acceptOperatorResult();
                sendJson(res, {{"accepted", true}});
              }));

  server.Post(R"(/api/runs/([^/]+)/operator/auto)",
              guarded([&manager](const httplib::Request& req, httplib::Response& res) {
                std::shared_ptr<LiveRun> live_run = requireLive(manager, req.matches[1]);
                parseBodyObject(req.body, {}, true);
                requirePending(*live_run);
                live_run->run->answerOperatorAutomatically();
                sendJson(res, {{"answered", true}});
              }));

  // The page's libraries (web/package.json, installed by scripts/setup) and the robot's URDF with
  // any meshes it names; like the page's own files they need no token.
  server.Get(
      R"(/vendor/([^/]+)/(.+))",
      guarded([ctx](const httplib::Request& req, httplib::Response& res) {
        const std::string package = req.matches[1];
        const std::string relative = req.matches[2];
        const auto& packages = vendorPackages();
        auto found = std::find_if(packages.begin(), packages.end(),
                                  [&](const PackageFolders& p) { return package == p.package; });
        if (found == packages.end()) {
          throw ApiError(404, "not_found", "the page uses no package '" + package + "'", req.path);
        }
        const std::filesystem::path folder =
            std::filesystem::path(ctx->source_root) / "web" / "node_modules" / package;
        if (!std::filesystem::is_regular_file(folder / "package.json")) {
          throw ApiError(500, "not_installed",
                         "the page's library '" + package + "' is not installed (" +
                             folder.string() +
                             " is missing): run scripts/setup, which "
                             "runs npm ci in web/",
                         req.path);
        }
        const bool allowed = std::any_of(
            found->folders.begin(), found->folders.end(),
            [&](const std::string& f) { return relative.compare(0, f.size(), f) == 0; });
        if (!allowed) {
          throw ApiError(404, "not_found", "the page serves only some folders of '" + package + "'",
                         req.path);
        }
        sendFileUnder(folder, relative, req, res);
      }));

  server.Get(R"(/robot/(.+))", guarded([ctx](const httplib::Request& req, httplib::Response& res) {
               sendFileUnder(std::filesystem::path(ctx->source_root) / "assets" / "robot",
                             req.matches[1], req, res);
             }));

  // Anything else under /api: 405 (with the methods the path has) when the path exists with
  // another method, else 404.
  static const std::vector<std::pair<std::regex, const char*>> kKnownPaths = {
      {std::regex(R"(/api/(health|scenarios|openapi\.json|report))"), "GET"},
      {std::regex(R"(/api/runs)"), "GET, POST"},
      {std::regex(R"(/api/runs/[^/]+)"), "GET"},
      {std::regex(R"(/api/runs/[^/]+/(pause|resume|stop|step|operator/(points|accept|auto)))"),
       "POST"},
      {std::regex(R"(/api/runs/[^/]+/(tree|breakpoints))"), "GET, POST"},
      {std::regex(R"(/api/runs/[^/]+/breakpoints/[^/]+)"), "DELETE"},
      {std::regex(
           R"(/api/runs/[^/]+/(report|camera\.png|depth\.png|map\.png|map|scene|state|)"
           R"(tree/xml|tree/nodes/[^/]+|events|operator|operator/(picture\.png|overlay\.png)))"),
       "GET"}};
  const Handler fallback = [](const httplib::Request& req, httplib::Response& res) {
    for (const auto& [known, allow] : kKnownPaths) {
      if (std::regex_match(req.path, known)) {
        res.set_header("Allow", allow);
        sendError(res, 405, "method_not_allowed",
                  req.method + " is not allowed on " + req.path + " (allowed: " + allow + ")",
                  req.path);
        return;
      }
    }
    sendError(res, 404, "no_route", "no API endpoint " + req.method + " " + req.path, req.path);
  };
  server.Get("/api/.*", guarded(fallback));
  server.Post("/api/.*", guarded(fallback));
  server.Put("/api/.*", guarded(fallback));
  server.Patch("/api/.*", guarded(fallback));
  server.Delete("/api/.*", guarded(fallback));
}

}  // namespace evb::server
