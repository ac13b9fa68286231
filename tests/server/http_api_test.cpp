// The REST API over real HTTP on loopback, without a live run: health, scenarios, OpenAPI, static
// files, access token, every error path of the request bodies, unknown runs, past runs after a
// restart.
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "server/api/api.h"
#include "tests/server/server_fixture.h"

namespace evb::server::testing {
namespace {

TEST(HttpApi, HealthAndScenariosAnswerJson) {
  TestServer server;
  httplib::Client client = server.client();
  httplib::Result health = client.Get("/api/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  EXPECT_EQ(bodyOf(health)["status"], "ok");
  EXPECT_EQ(bodyOf(health)["active_runs"], 0);

  httplib::Result scenarios = client.Get("/api/scenarios");
  ASSERT_TRUE(scenarios);
  EXPECT_EQ(scenarios->status, 200);
  std::set<std::string> listed;
  const json body = bodyOf(scenarios);
  for (const json& item : body["scenarios"]) listed.insert(item["name"]);
  std::set<std::string> on_disk;
  for (const auto& entry : std::filesystem::directory_iterator(std::filesystem::path(sourceRoot()) /
                                                               "assets/scenarios")) {
    if (entry.path().extension() == ".json") on_disk.insert(entry.path().stem().string());
  }
  EXPECT_EQ(listed, on_disk);
}

TEST(HttpApi, OpenApiDescribesEveryEndpoint) {
  TestServer server;
  httplib::Result result = server.client().Get("/api/openapi.json");
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200);
  const json doc = bodyOf(result);
  EXPECT_EQ(doc["openapi"].get<std::string>().substr(0, 2), "3.");
  for (const char* path : {"/api/health",
                           "/api/scenarios",
                           "/api/openapi.json",
                           "/api/runs",
                           "/api/runs/{id}",
                           "/api/runs/{id}/pause",
                           "/api/runs/{id}/resume",
                           "/api/runs/{id}/stop",
                           "/api/runs/{id}/step",
                           "/api/runs/{id}/breakpoints",
                           "/api/runs/{id}/breakpoints/{node}",
                           "/api/runs/{id}/tree/nodes/{uid}",
                           "/api/runs/{id}/report",
                           "/api/runs/{id}/camera.png",
                           "/api/runs/{id}/depth.png",
                           "/api/runs/{id}/map.png",
                           "/api/runs/{id}/map",
                           "/api/runs/{id}/state",
                           "/api/runs/{id}/tree",
                           "/api/runs/{id}/events",
                           "/api/runs/{id}/operator",
                           "/api/runs/{id}/operator/picture.png",
                           "/api/runs/{id}/operator/overlay.png",
                           "/api/runs/{id}/operator/points",
                           "/api/runs/{id}/operator/accept",
                           "/api/runs/{id}/operator/auto"}) {
    EXPECT_TRUE(doc["paths"].contains(path)) << path;
  }
}

TEST(HttpApi, StaticFilesComeOnlyFromWeb) {
  TestServer server;
  httplib::Client client = server.client();
  httplib::Result index = client.Get("/");
  ASSERT_TRUE(index);
  EXPECT_EQ(index->status, 200);
  EXPECT_EQ(index->get_header_value("Content-Type"), "text/html; charset=utf-8");
  EXPECT_NE(index->body.find("<html"), std::string::npos);
  httplib::Result script = client.Get("/app.js");
  ASSERT_TRUE(script);
  EXPECT_EQ(script->status, 200);
  EXPECT_EQ(script->get_header_value("Content-Type"), "text/javascript; charset=utf-8");

  // Escapes from web/ (the repository root holds CMakeLists.txt one level up).
  for (const char* path : {"/../CMakeLists.txt", "/%2e%2e/CMakeLists.txt", "/..%2fCMakeLists.txt",
                           "/./index.html", "/css/../../CMakeLists.txt", "/..\\CMakeLists.txt"}) {
    httplib::Result escape = client.Get(path);
    ASSERT_TRUE(escape) << path;
    EXPECT_TRUE(escape->status == 400 || escape->status == 404) << path << " -> " << escape->status;
    EXPECT_EQ(escape->body.find("cmake_minimum_required"), std::string::npos) << path;
  }
  httplib::Result missing = client.Get("/no-such-file.js");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
  EXPECT_EQ(errorOf(missing)["code"], "not_found");
}

TEST(HttpApi, UnknownRunIdsAre404OnEveryRunEndpoint) {
  TestServer server;
  httplib::Client client = server.client();
  for (const char* suffix :
       {"", "/report", "/camera.png", "/depth.png", "/map.png", "/map", "/state", "/tree",
        "/events", "/operator", "/operator/picture.png", "/operator/overlay.png"}) {
    httplib::Result result = client.Get((std::string("/api/runs/404") + suffix).c_str());
    ASSERT_TRUE(result) << suffix;
    EXPECT_EQ(result->status, 404) << suffix;
    const json error = errorOf(result);
    EXPECT_EQ(error["code"], "unknown_run") << suffix;
    EXPECT_EQ(error["where"], "/api/runs/404");
  }
  for (const char* suffix :
       {"/pause", "/resume", "/stop", "/operator/points", "/operator/accept", "/operator/auto"}) {
    httplib::Result result =
        client.Post((std::string("/api/runs/nope") + suffix).c_str(), "{}", "application/json");
    ASSERT_TRUE(result) << suffix;
    EXPECT_EQ(result->status, 404) << suffix;
    EXPECT_EQ(errorOf(result)["code"], "unknown_run") << suffix;
  }
}

// The tree's debugging endpoints refuse what names nothing or does not parse, and leave the run
// as it was: a breakpoint on an unknown node is 404, a broken tree 422 with its line.
TEST(HttpApi, BreakpointsAndTreeReloadsRefuseBadInput) {
  TestServer server;
  httplib::Client client = server.client();
  httplib::Result created = client.Post(
      "/api/runs", R"({"scenario":"mini","seed":1,"operator":"none","realtime_factor":0.05})",
      "application/json");
  ASSERT_TRUE(created);
  ASSERT_EQ(created->status, 201) << created->body;
  const std::string run = "/api/runs/" + bodyOf(created)["id"].get<std::string>();

  httplib::Result result =
      client.Post(run + "/breakpoints", R"({"node":"NoSuchNode"})", "application/json");
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, 404);
  EXPECT_EQ(errorOf(result)["code"], "unknown_node");
  result = client.Post(run + "/breakpoints", "{}", "application/json");
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, 400);
  EXPECT_EQ(errorOf(result)["where"], "node");
  result = client.Delete(run + "/breakpoints/NoSuchNode");
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, 404);
  result = client.Get(run + "/tree/nodes/abc");
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, 400);
  result = client.Get(run + "/tree/nodes/9999");
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, 404);

  // A breakpoint on every Grasp is listed with its nodes.
  result = client.Post(run + "/breakpoints", R"({"node":"Grasp"})", "application/json");
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 201) << result->body;
  EXPECT_EQ(bodyOf(result)["added"].size(), 4u);
  result = client.Get(run + "/breakpoints");
  ASSERT_TRUE(result);
  EXPECT_EQ(bodyOf(result)["breakpoints"].size(), 4u);

  // Line 3 opens a Sequence that is never closed.
  const std::string broken =
      "<root BTCPP_format=\"4\">\n  <BehaviorTree ID=\"Main\">\n    <Sequence>\n"
      "  </BehaviorTree>\n</root>\n";
  result = client.Post(run + "/tree", broken, "application/xml");
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, 422);
  const json error = errorOf(result);
  EXPECT_EQ(error["code"], "bad_tree");
  EXPECT_EQ(error["where"].get<std::string>().rfind("line ", 0), 0u) << error.dump();
  ASSERT_TRUE(error["diagnostics"].is_array() && !error["diagnostics"].empty()) << error.dump();
  EXPECT_GT(error["diagnostics"][0]["line"].get<int>(), 0);
  // An unknown node type names its line too.
  result = client.Post(run + "/tree",
                       json{{"xml",
                             "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n"
                             "  <NoSuchAction/>\n</BehaviorTree>\n</root>"}}
                           .dump(),
                       "application/json");
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, 422);
  EXPECT_EQ(errorOf(result)["where"], "line 3") << result->body;
  result = client.Post(run + "/tree", "  \n", "application/xml");
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, 400);
  result = client.Get(run + "/tree");
  ASSERT_TRUE(result);
  EXPECT_EQ(bodyOf(result)["version"], 1);
  EXPECT_TRUE(bodyOf(result)["version_pending"].is_null());
  client.Post(run + "/stop", "{}", "application/json");
}

struct BadBody {
  const char* body;
  int status;
  const char* code;
  const char* where;
};

TEST(HttpApi, BadRunBodiesAreRejectedWithCodeAndWhere) {
  TestServer server;
  httplib::Client client = server.client();
  const std::vector<BadBody> cases = {
      {"{\"scenario\": \"mini\",", 400, "bad_json", "byte 21"},
      {"", 400, "bad_json", "byte 1"},
      {"[1, 2]", 400, "wrong_type", "/"},
      {"{\"scenario\": \"mini\", \"speed\": 3}", 400, "unknown_field", "/speed"},
      {"{\"seed\": 1}", 400, "missing_field", "/scenario"},
      {"{\"scenario\": 7}", 400, "wrong_type", "/scenario"},
      {"{\"scenario\": \"mini\", \"seed\": \"1\"}", 400, "wrong_type", "/seed"},
      {"{\"scenario\": \"mini\", \"seed\": 1.5}", 400, "wrong_type", "/seed"},
      {"{\"scenario\": \"mini\", \"seed\": -1}", 422, "invalid_value", "/seed"},
      {"{\"scenario\": \"no_such_case\"}", 422, "unknown_scenario", "/scenario"},
      {"{\"scenario\": \"../../etc/passwd\"}", 422, "unknown_scenario", "/scenario"},
      {"{\"scenario\": \"mini\", \"operator\": \"human\"}", 422, "invalid_value", "/operator"},
      {"{\"scenario\": \"mini\", \"operator\": true}", 400, "wrong_type", "/operator"},
      {"{\"scenario\": \"mini\", \"realtime_factor\": -1}", 422, "invalid_value",
       "/realtime_factor"},
      {"{\"scenario\": \"mini\", \"operator_faults\": 1.5}", 422, "invalid_value",
       "/operator_faults"},
  };
  for (const BadBody& bad : cases) {
    httplib::Result result = client.Post("/api/runs", bad.body, "application/json");
    ASSERT_TRUE(result) << bad.body;
    EXPECT_EQ(result->status, bad.status) << bad.body << " -> " << result->body;
    const json error = errorOf(result);
    EXPECT_EQ(error["code"], bad.code) << bad.body;
    EXPECT_EQ(error["where"], bad.where) << bad.body;
  }
  // Nothing was created by any of them.
  EXPECT_TRUE(bodyOf(client.Get("/api/runs"))["runs"].empty());
  EXPECT_TRUE(server.store().listRuns().empty());
}

TEST(HttpApi, OversizedBodiesAre413) {
  TestServer server;  // 16 KiB limit
  const std::string big = "{\"scenario\": \"" + std::string(20000, 'a') + "\"}";
  httplib::Result result = server.client().Post("/api/runs", big, "application/json");
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, 413);
  EXPECT_EQ(errorOf(result)["code"], "payload_too_large");
  // The server still answers afterwards.
  httplib::Result health = server.client().Get("/api/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
}

TEST(HttpApi, UnknownRoutesAre404AndWrongMethods405) {
  TestServer server;
  httplib::Client client = server.client();
  httplib::Result nothing = client.Get("/api/nothing");
  ASSERT_TRUE(nothing);
  EXPECT_EQ(nothing->status, 404);
  EXPECT_EQ(errorOf(nothing)["code"], "no_route");
  httplib::Result get_pause = client.Get("/api/runs/1/pause");
  ASSERT_TRUE(get_pause);
  EXPECT_EQ(get_pause->status, 405);
  EXPECT_EQ(errorOf(get_pause)["code"], "method_not_allowed");
  httplib::Result delete_runs = client.Delete("/api/runs");
  ASSERT_TRUE(delete_runs);
  EXPECT_EQ(delete_runs->status, 405);
  httplib::Result limit = client.Get("/api/runs?limit=abc");
  ASSERT_TRUE(limit);
  EXPECT_EQ(limit->status, 400);
  EXPECT_EQ(errorOf(limit)["where"], "?limit");
}

TEST(HttpApi, WithATokenEveryApiRequestNeedsTheBearerHeader) {
  TestServer server(tempPath("token"), "s3cret-token");
  httplib::Client anonymous = server.client();
  httplib::Result none = anonymous.Get("/api/health");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 401);
  EXPECT_EQ(none->get_header_value("WWW-Authenticate"), "Bearer realm=\"evbsort\"");
  EXPECT_EQ(errorOf(none)["code"], "unauthorized");
  httplib::Result post =
      anonymous.Post("/api/runs", "{\"scenario\": \"mini\"}", "application/json");
  ASSERT_TRUE(post);
  EXPECT_EQ(post->status, 401);
  httplib::Result wrong = server.client("s3cret-tokem").Get("/api/runs");
  ASSERT_TRUE(wrong);
  EXPECT_EQ(wrong->status, 401);
  httplib::Result right = server.client("s3cret-token").Get("/api/runs");
  ASSERT_TRUE(right);
  EXPECT_EQ(right->status, 200);
  // The page itself loads without the token (it asks for it when the API says 401).
  httplib::Result page = anonymous.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
}

TEST(HttpApi, NonLoopbackAddressesNeedAToken) {
  EXPECT_TRUE(HttpServer::isLoopback("127.0.0.1"));
  EXPECT_TRUE(HttpServer::isLoopback("127.1.2.3"));
  EXPECT_TRUE(HttpServer::isLoopback("localhost"));
  EXPECT_TRUE(HttpServer::isLoopback("::1"));
  EXPECT_FALSE(HttpServer::isLoopback("0.0.0.0"));
  EXPECT_FALSE(HttpServer::isLoopback("192.168.1.10"));
  EXPECT_FALSE(HttpServer::isLoopback("example.org"));

  ResultsStore store(":memory:");
  RunManager manager(RunManager::Options{sourceRoot()}, store);
  HttpServerOptions options;
  options.host = "0.0.0.0";
  options.port = 0;
  options.source_root = sourceRoot();
  HttpServer open_server(options, manager);
  EXPECT_THROW(open_server.start(), std::invalid_argument);

  options.token = "t0ken";
  HttpServer guarded_server(options, manager);
  const int port = guarded_server.start();
  httplib::Client client("127.0.0.1", port);
  httplib::Result without = client.Get("/api/health");
  ASSERT_TRUE(without);
  EXPECT_EQ(without->status, 401);
  client.set_bearer_token_auth("t0ken");
  httplib::Result with = client.Get("/api/health");
  ASSERT_TRUE(with);
  EXPECT_EQ(with->status, 200);
}

TEST(HttpApi, PastRunsAreListedAfterARestart) {
  const std::string db = tempPath("restart");
  {
    ResultsStore store(db);
    RunRecord record;
    record.scenario = "mini";
    record.seeds = {5};
    record.operator_mode = "auto";
    record.source = "run";
    const std::string id = store.beginRun(record);
    store.updateProgress(id, "finished", 321.0, 12.0, 3, 3);
    const json trial = {
        {"seed", 5},
        {"sim_time_s", 321.0},
        {"wall_time_s", 12.0},
        {"operator_time_s", 9.0},
        {"classes", {{"battery_module", {{"placed", 3}, {"total", 3}, {"time_s", 300.0}}}}},
        {"parts", json::array()}};
    store.recordTrial(id, 0, trial.dump());
    store.finishRun(
        id, "finished",
        summarizeReport(
            json{{"scenario", "mini"}, {"seeds", {5}}, {"trials", json::array({trial})}}.dump()));
  }
  TestServer server(db);
  httplib::Client client = server.client();
  const json runs = bodyOf(client.Get("/api/runs"))["runs"];
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0]["id"], "1");
  EXPECT_EQ(runs[0]["status"], "finished");
  EXPECT_EQ(runs[0]["parts_placed"], 3);
  EXPECT_EQ(runs[0]["live"], false);
  const json run = bodyOf(client.Get("/api/runs/1"));
  EXPECT_EQ(run["scenario"], "mini");
  EXPECT_EQ(run["seed"], 5);
  const json report = bodyOf(client.Get("/api/runs/1/report"));
  EXPECT_EQ(report["summary"]["placed"], 3);
  EXPECT_DOUBLE_EQ(report["summary"]["success_rate"].get<double>(), 1.0);
  // Live data and controls are gone with the process that ran it.
  httplib::Result camera = client.Get("/api/runs/1/camera.png");
  ASSERT_TRUE(camera);
  EXPECT_EQ(camera->status, 409);
  EXPECT_EQ(errorOf(camera)["code"], "run_not_live");
  httplib::Result pause = client.Post("/api/runs/1/pause", "", "application/json");
  ASSERT_TRUE(pause);
  EXPECT_EQ(pause->status, 409);
}

// Hostile input, row 1: a path that decodes to invalid UTF-8 made the server abort (nlohmann's
// dump() throws on invalid UTF-8 while building the error JSON, and threw again in the exception
// handler). Static paths need no token, so one packet stopped a token-protected server.
TEST(HttpApi, InvalidUtf8InAPathIsAJsonErrorAndTheServerGoesOn) {
  TestServer server(tempPath("utf8"), "s3cret-token");
  const std::string replacement = "\xef\xbf\xbd";  // U+FFFD stands for each invalid byte
  httplib::Client anonymous = server.client();
  httplib::Client client = server.client("s3cret-token");
  for (const char* path : {"/%ff", "/%ff/", "/css/%c3%28.css", "/%ed%a0%80.js"}) {
    httplib::Result result = anonymous.Get(path);
    ASSERT_TRUE(result) << path << ": no answer (did the server abort?)";
    EXPECT_EQ(result->status, 404) << path;
    EXPECT_EQ(errorOf(result)["code"], "not_found") << path;
  }
  for (const char* path : {"/api/runs/%ff/state", "/api/runs/%ff", "/api/runs/%ff/events",
                           "/api/runs/%c0%af/tree", "/api/%ff"}) {
    httplib::Result result = client.Get(path);
    ASSERT_TRUE(result) << path << ": no answer (did the server abort?)";
    EXPECT_EQ(result->status, 404) << path;
    const json error = errorOf(result);
    EXPECT_NE(error.value("where", "").find(replacement), std::string::npos) << error.dump();
    EXPECT_NE(error.value("message", "").find(replacement), std::string::npos) << error.dump();
  }
  httplib::Result post = client.Post("/api/runs/%ff/pause", "{}", "application/json");
  ASSERT_TRUE(post);
  EXPECT_EQ(post->status, 404);
  EXPECT_EQ(errorOf(post)["code"], "unknown_run");
  // A raw 0xff byte in the request line, on a static path and on an API path (no token: 401).
  const std::string raw_static = rawExchange(
      server.port(), "GET /\xff.js HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(rawStatus(raw_static), 404) << raw_static;
  EXPECT_EQ(rawError(raw_static)["code"], "not_found");
  const std::string raw_api = rawExchange(
      server.port(), "GET /api/runs/\xff HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(rawStatus(raw_api), 401) << raw_api;
  // Errors httplib answers itself (another method on a static path) go through the same code.
  const std::string raw_put = rawExchange(
      server.port(),
      "PUT /%ff HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 0\r\nConnection: close\r\n\r\n");
  EXPECT_TRUE(rawStatus(raw_put) == 404 || rawStatus(raw_put) == 405) << raw_put;
  EXPECT_FALSE(rawError(raw_put).empty()) << raw_put;
  // Still serving.
  httplib::Result health = client.Get("/api/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
}

// Hostile input, row 2: a body with invalid UTF-8 was 500 (the parse error's message quoted the
// byte, and the error JSON could not be written).
TEST(HttpApi, BodiesWithInvalidUtf8Are400BadJson) {
  TestServer server;
  httplib::Client client = server.client();
  for (const char* body :
       {"{\"scenario\":\"\xff\"}", "{\"scenario\":\"mini\",\"\xfe\":1}",
        "{\"scenario\":\"\xc0\xaf\"}", "{\"scenario\":\"\xed\xa0\x80\"}", "\xff"}) {
    httplib::Result result = client.Post("/api/runs", body, "application/json");
    ASSERT_TRUE(result) << body;
    EXPECT_EQ(result->status, 400) << body << " -> " << result->body;
    const json error = errorOf(result);
    EXPECT_EQ(error["code"], "bad_json") << result->body;
    EXPECT_EQ(error.value("where", "").rfind("byte ", 0), 0u) << result->body;
  }
  EXPECT_TRUE(server.store().listRuns().empty());
}

// Hostile input, row 3: numbers outside a double's range (nlohmann throws out_of_range 406 while
// parsing) were 500. Now 422 `invalid_value` with `where` = the number's JSON path.
TEST(HttpApi, OutOfRangeNumbersAre422NamingTheField) {
  TestServer server;
  httplib::Client client = server.client();
  const std::string digits(5000, '9');
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{\"scenario\": \"mini\", \"seed\": 1e400}", "/seed"},
      {"{\"seed\": 1e400, \"scenario\": \"mini\"}", "/seed"},
      {"{\"scenario\": \"mini\", \"seed\": " + digits + "}", "/seed"},
      {"{\"scenario\": \"mini\", \"seed\": -" + digits + "}", "/seed"},
      {"{\"scenario\": \"mini\", \"seed\": 0." + digits + "e999}", "/seed"},
      {"{\"scenario\": \"mini\", \"realtime_factor\": -1E+400}", "/realtime_factor"},
      {"{\"scenario\": \"mini\", \"operator_faults\": 1e400}", "/operator_faults"},
      {"{\"scenario\": \"mini\", \"seed\": [1, {\"a\": 1e400}]}", "/seed/1/a"},
      {"{\"scenario\": \"mini\", \"a/b~\": [[0], [1, 2, 1e400]]}", "/a~1b~0/1/2"},
      {"[0, 1e400]", "/1"},
      {"1e400", "/"},
      // An integer beyond 64 bits is representable as a double but not as a seed.
      {"{\"scenario\": \"mini\", \"seed\": 18446744073709551616}", "/seed"},
  };
  for (const auto& [body, where] : cases) {
    httplib::Result result = client.Post("/api/runs", body, "application/json");
    ASSERT_TRUE(result) << body.substr(0, 80);
    EXPECT_EQ(result->status, 422) << body.substr(0, 80) << " -> " << result->body.substr(0, 300);
    const json error = errorOf(result);
    EXPECT_EQ(error["code"], "invalid_value") << result->body.substr(0, 300);
    EXPECT_EQ(error["where"], where) << body.substr(0, 80);
    EXPECT_LT(result->body.size(), 1000u) << "the error quotes the whole number";
  }
  // Tiny numbers are fine (they round to 0), and the largest seed is accepted by the parser.
  httplib::Result tiny =
      client.Post("/api/runs", "{\"scenario\": \"mini\", \"operator_faults\": 1e-400, \"x\": 1}",
                  "application/json");
  ASSERT_TRUE(tiny);
  EXPECT_EQ(errorOf(tiny)["where"], "/x");
  EXPECT_TRUE(server.store().listRuns().empty());
  ASSERT_TRUE(client.Get("/api/health"));
}

// Hostile input, row 5: cpp-httplib sets SO_REUSEPORT, so a second server on a port in use
// started and shared it (the kernel split the connections between the two).
TEST(HttpApi, APortInUseIsRefusedNotShared) {
  // A socket bound the way an earlier evbsort bound its port (SO_REUSEADDR and SO_REUSEPORT).
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  const int yes = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  setsockopt(fd, SOL_SOCKET, SO_REUSEPORT, &yes, sizeof(yes));
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = 0;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)), 0);
  ASSERT_EQ(::listen(fd, 4), 0);
  socklen_t length = sizeof(address);
  ASSERT_EQ(getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length), 0);
  const int port = ntohs(address.sin_port);

  ResultsStore store(":memory:");
  RunManager manager(RunManager::Options{sourceRoot()}, store);
  HttpServerOptions options;
  options.host = "127.0.0.1";
  options.port = port;
  options.source_root = sourceRoot();
  const std::string expected = "port " + std::to_string(port) + " on 127.0.0.1 is in use";
  {
    HttpServer second(options, manager);
    try {
      second.start();
      ADD_FAILURE() << "the server started on port " << port << ", which is in use";
    } catch (const std::runtime_error& error) {
      EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << error.what();
    }
  }
  ::close(fd);

  // Nor does a second server share the port of a running one.
  TestServer first;
  options.port = first.port();
  HttpServer third(options, manager);
  EXPECT_THROW(third.start(), std::runtime_error);
  httplib::Result health = first.client().Get("/api/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
}

// Hostile input, row 6: httplib reads a POST/PUT/PATCH body without Content-Length until the
// connection closes, so `curl -X POST .../pause` got 400 after the 10 s read timeout and a bodiless
// PUT hung as long. A request without Content-Length or Transfer-Encoding has no body
// (RFC 9112 6.3): POST reaches its handler with an empty body, PUT/PATCH are 405 at once.
TEST(HttpApi, ABodilessPostIsAnEmptyBodyAndPutOrPatchAre405AtOnce) {
  TestServer server;
  const auto exchange = [&](const std::string& method, const std::string& path) {
    const auto start = std::chrono::steady_clock::now();
    const std::string answer = rawExchange(
        server.port(),
        method + " " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n", 3.0);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_LT(seconds, 1.5) << method << " " << path;
    return answer;
  };
  const std::string pause = exchange("POST", "/api/runs/nope/pause");
  EXPECT_EQ(rawStatus(pause), 404) << pause;
  EXPECT_EQ(rawError(pause)["code"], "unknown_run") << pause;
  const std::string create = exchange("POST", "/api/runs");
  EXPECT_EQ(rawStatus(create), 400) << create;
  EXPECT_EQ(rawError(create)["code"], "bad_json") << create;

  struct WrongMethod {
    const char* method;
    const char* path;
    const char* allow;
  };
  for (const WrongMethod& wrong : std::vector<WrongMethod>{{"PUT", "/api/runs", "GET, POST"},
                                                           {"PATCH", "/api/runs/1", "GET"},
                                                           {"PUT", "/api/runs/1/pause", "POST"},
                                                           {"PATCH", "/api/health", "GET"},
                                                           {"DELETE", "/api/runs/1/events", "GET"},
                                                           {"PUT", "/index.html", "GET"},
                                                           {"PATCH", "/", "GET"},
                                                           {"POST", "/app.js", "GET"},
                                                           {"DELETE", "/app.js", "GET"}}) {
    const std::string answer = exchange(wrong.method, wrong.path);
    EXPECT_EQ(rawStatus(answer), 405) << wrong.method << " " << wrong.path << ": " << answer;
    EXPECT_EQ(rawHeader(answer, "Allow"), wrong.allow) << wrong.method << " " << wrong.path;
    EXPECT_EQ(rawHeader(answer, "Content-Type"), "application/json") << answer;
    EXPECT_EQ(rawError(answer)["code"], "method_not_allowed") << answer;
  }
  const std::string nothing = exchange("PUT", "/api/nothing");
  EXPECT_EQ(rawStatus(nothing), 404) << nothing;
  EXPECT_TRUE(server.store().listRuns().empty());
}

TEST(HttpApi, EachScenarioHasAMapViewWithItsBinsAndAFreeStartCell) {
  ResultsStore store(":memory:");
  RunManager manager(RunManager::Options{sourceRoot()}, store);
  ApiContext context(manager, sourceRoot());
  const std::vector<std::string> names = scenarioNames(sourceRoot());
  ASSERT_FALSE(names.empty());
  for (const std::string& name : names) {
    std::shared_ptr<const SceneView> view = sceneView(context, name);
    EXPECT_EQ(sceneView(context, name), view) << "built once per scenario";
    const json& map = view->info["map"];
    const int width = map["width"];
    const int height = map["height"];
    const double resolution = map["resolution_m"];
    ASSERT_GT(width, 0) << name;
    const cv::Mat image =
        cv::imdecode(std::vector<unsigned char>(view->map_png.begin(), view->map_png.end()),
                     cv::IMREAD_UNCHANGED);
    ASSERT_EQ(image.cols, width) << name;
    ASSERT_EQ(image.rows, height) << name;
    std::ifstream in(std::filesystem::path(sourceRoot()) / "assets/scenarios" / (name + ".json"));
    const json scenario = json::parse(in);
    EXPECT_EQ(view->info["bins"].size(), scenario["bins"].size()) << name;
    // The robot's start cell is free (white); the tray centre lies in the table (black).
    const auto pixel = [&](double x, double y) {
      const int ix = static_cast<int>((x - map["origin"]["x"].get<double>()) / resolution);
      const int iy = static_cast<int>((y - map["origin"]["y"].get<double>()) / resolution);
      return static_cast<int>(image.at<unsigned char>(height - 1 - iy, ix));
    };
    const json& start = view->info["start_pose"];
    EXPECT_EQ(pixel(start["x"], start["y"]), 255) << name;
    const json& tray = view->info["tray"]["center"];
    EXPECT_EQ(pixel(tray[0], tray[1]), 0) << name;
  }
}

}  // namespace
}  // namespace evb::server::testing
