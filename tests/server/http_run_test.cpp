// The REST API over real HTTP with live `mini` runs: create, watch (camera, depth, state, tree,
// events), pause/resume, the operator's error paths and answers, the finished run's report and
// store rows, stopping, the active-run limit.
#include <cstring>
#include <opencv2/imgcodecs.hpp>

#include "tests/server/server_fixture.h"

namespace evb::server::testing {
namespace {

std::string createRun(httplib::Client& client, const std::string& operator_mode,
                      std::uint64_t seed = 1) {
  const json body = {
      {"scenario", "mini"}, {"seed", seed}, {"operator", operator_mode}, {"realtime_factor", 0.0}};
  httplib::Result result = client.Post("/api/runs", body.dump(), "application/json");
  EXPECT_TRUE(result);
  if (!result) return "";
  EXPECT_EQ(result->status, 201) << result->body;
  const std::string id = bodyOf(result).value("id", "");
  EXPECT_EQ(result->get_header_value("Location"), "/api/runs/" + id);
  return id;
}

json pendingRequest(httplib::Client& client, const std::string& id, double timeout_s) {
  json request;
  waitFor(
      [&] {
        request = bodyOf(client.Get(("/api/runs/" + id + "/operator").c_str()));
        return request.value("pending", false);
      },
      timeout_s);
  return request;
}

std::string statusOf(httplib::Client& client, const std::string& id) {
  return bodyOf(client.Get(("/api/runs/" + id).c_str())).value("status", "");
}

TEST(HttpRun, AWebOperatorRunIsWatchedAnsweredAndRecorded) {
  TestServer server;
  httplib::Client client = server.client();
  const std::string id = createRun(client, "web");
  ASSERT_FALSE(id.empty());
  const std::string run = "/api/runs/" + id;
  const json info = bodyOf(client.Get(run.c_str()));
  EXPECT_EQ(info["live"], true);
  EXPECT_EQ(info["operator"], "web");
  EXPECT_EQ(info["scenario"], "mini");

  // The first operator request comes once the robot looks at the table.
  json request = pendingRequest(client, id, 90.0);
  ASSERT_TRUE(request.value("pending", false)) << request.dump();
  ASSERT_FALSE(request["labels"].empty());
  const std::uint64_t frame = request["frame"];

  httplib::Result camera = client.Get((run + "/camera.png").c_str());
  ASSERT_TRUE(camera);
  ASSERT_EQ(camera->status, 200);
  EXPECT_EQ(camera->get_header_value("Content-Type"), "image/png");
  EXPECT_GE(std::stoull(camera->get_header_value("X-Frame-Number")), 1u);
  const cv::Mat rgb = cv::imdecode(
      std::vector<unsigned char>(camera->body.begin(), camera->body.end()), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(rgb.cols, 640);
  EXPECT_EQ(rgb.rows, 480);
  EXPECT_EQ(rgb.channels(), 3);
  httplib::Result depth = client.Get((run + "/depth.png").c_str());
  ASSERT_TRUE(depth);
  ASSERT_EQ(depth->status, 200);
  const cv::Mat depth_mm = cv::imdecode(
      std::vector<unsigned char>(depth->body.begin(), depth->body.end()), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(depth_mm.type(), CV_16UC1);
  EXPECT_EQ(depth_mm.cols, 640);
  httplib::Result picture = client.Get((run + "/operator/picture.png").c_str());
  ASSERT_TRUE(picture);
  EXPECT_EQ(picture->status, 200);
  EXPECT_EQ(picture->get_header_value("Content-Type"), "image/png");

  const json state = bodyOf(client.Get((run + "/state").c_str()));
  for (const char* key : {"status", "sim_time_s", "base_estimate", "base_truth", "global_path",
                          "elastic_band", "laser_points", "obstacles", "parts", "held_part"}) {
    EXPECT_TRUE(state.contains(key)) << key;
  }
  EXPECT_GT(state["sim_time_s"].get<double>(), 0.0);
  EXPECT_FALSE(state["parts"].empty());
  const json tree = bodyOf(client.Get((run + "/tree").c_str()));
  ASSERT_FALSE(tree["nodes"].empty());
  int running = 0;
  int current = 0;
  for (const json& node : tree["nodes"]) {
    running += node["status"] == "RUNNING";
    current += node["current"].get<bool>();
  }
  EXPECT_GE(running, 1);
  EXPECT_GE(current, 1);

  // The event stream replays recent events and goes on.
  std::string stream;
  httplib::Client sse = server.client();
  sse.Get((run + "/events").c_str(), [&](const char* data, std::size_t length) {
    stream.append(data, length);
    return stream.find("\n\n") == std::string::npos;  // stop after the first whole message
  });
  EXPECT_EQ(stream.rfind("id: ", 0), 0u) << stream;
  EXPECT_NE(stream.find("\nevent: "), std::string::npos);
  EXPECT_NE(stream.find("\ndata: {\"seq\":"), std::string::npos);

  // Operator error paths: none of them touches the request.
  const std::string points_url = run + "/operator/points";
  const std::size_t n = request["labels"].size();
  json points = json::array();
  for (std::size_t i = 0; i < n; ++i) points.push_back({{"u", 300.0 + 5 * i}, {"v", 200.0}});
  struct Case {
    json body;
    int status;
    const char* code;
    const char* where;
  };
  json out_of_image = points;
  out_of_image[0]["u"] = 640.0;
  json negative = points;
  negative[n - 1]["v"] = -0.5;
  json extra_field = points;
  extra_field[0]["w"] = 1;
  json too_few = points;
  too_few.erase(too_few.size() - 1);
  const std::vector<Case> cases = {
      {{{"frame", frame}, {"points", out_of_image}}, 422, "out_of_image", "/points/0/u"},
      {{{"frame", frame}, {"points", negative}}, 422, "out_of_image", nullptr},
      {{{"frame", frame}, {"points", too_few}}, 422, "wrong_point_count", "/points"},
      {{{"frame", frame + 1000}, {"points", points}}, 409, "stale_frame", "/frame"},
      {{{"frame", "now"}, {"points", points}}, 400, "wrong_type", "/frame"},
      {{{"frame", frame}, {"points", "many"}}, 400, "wrong_type", "/points"},
      {{{"frame", frame}, {"points", extra_field}}, 400, "unknown_field", "/points/0/w"},
      {{{"frame", frame}}, 400, "missing_field", "/points"},
      {{{"frame", frame}, {"points", points}, {"hint", 1}}, 400, "unknown_field", "/hint"},
  };
  for (const Case& c : cases) {
    httplib::Result result = client.Post(points_url.c_str(), c.body.dump(), "application/json");
    ASSERT_TRUE(result);
    EXPECT_EQ(result->status, c.status) << c.body.dump() << " -> " << result->body;
    const json error = errorOf(result);
    EXPECT_EQ(error["code"], c.code) << c.body.dump();
    if (c.where != nullptr) {
      EXPECT_EQ(error["where"], c.where);
    }
  }
  // Well-formed clicks on no part: the tracker's verdict comes back with its quality figures in
  // their units (the projection error is ViSP's mean edge angle, in degrees, not pixels).
  httplib::Result wrong = client.Post(
      points_url.c_str(), json{{"frame", frame}, {"points", points}}.dump(), "application/json");
  ASSERT_TRUE(wrong);
  EXPECT_EQ(wrong->status, 422) << wrong->body;
  const json wrong_error = errorOf(wrong);
  EXPECT_EQ(wrong_error["code"], "rejected");
  const json outcome = bodyOf(wrong).value("outcome", json::object());
  EXPECT_FALSE(outcome.value("accepted", true)) << wrong->body;
  EXPECT_FALSE(outcome.contains("projection_error_px")) << outcome.dump();
  ASSERT_TRUE(outcome.contains("projection_error_deg")) << outcome.dump();
  EXPECT_GE(outcome["projection_error_deg"].get<double>(), 0.0);
  EXPECT_LE(outcome["projection_error_deg"].get<double>(), 90.0);
  EXPECT_TRUE(pendingRequest(client, id, 1.0)["pending"].get<bool>());
  httplib::Result malformed = client.Post(points_url.c_str(), "{\"frame\": ", "application/json");
  ASSERT_TRUE(malformed);
  EXPECT_EQ(malformed->status, 400);
  httplib::Result early_accept =
      client.Post((run + "/operator/accept").c_str(), "", "application/json");
  ASSERT_TRUE(early_accept);
  EXPECT_EQ(early_accept->status, 409);
  EXPECT_EQ(errorOf(early_accept)["code"], "nothing_to_accept");
  EXPECT_TRUE(pendingRequest(client, id, 1.0)["pending"].get<bool>());

  // Pause and resume, each only from the right state.
  httplib::Result pause = client.Post((run + "/pause").c_str(), "", "application/json");
  ASSERT_TRUE(pause);
  EXPECT_EQ(pause->status, 200) << pause->body;
  EXPECT_EQ(bodyOf(pause)["status"], "paused");
  httplib::Result pause_again = client.Post((run + "/pause").c_str(), "", "application/json");
  ASSERT_TRUE(pause_again);
  EXPECT_EQ(pause_again->status, 409);
  httplib::Result resume = client.Post((run + "/resume").c_str(), "{}", "application/json");
  ASSERT_TRUE(resume);
  EXPECT_EQ(resume->status, 200) << resume->body;
  httplib::Result resume_again = client.Post((run + "/resume").c_str(), "", "application/json");
  ASSERT_TRUE(resume_again);
  EXPECT_EQ(resume_again->status, 409);
  httplib::Result pause_body =
      client.Post((run + "/pause").c_str(), "{\"now\": 1}", "application/json");
  ASSERT_TRUE(pause_body);
  EXPECT_EQ(pause_body->status, 400);

  // The simulated operator answers every request until the run ends.
  int answered = 0;
  const bool ended = waitFor(
      [&] {
        const std::string status = statusOf(client, id);
        if (status != "running" && status != "created") return true;
        if (bodyOf(client.Get((run + "/operator").c_str())).value("pending", false)) {
          httplib::Result answer =
              client.Post((run + "/operator/auto").c_str(), "", "application/json");
          if (answer && answer->status == 200) ++answered;
        }
        return false;
      },
      150.0);
  ASSERT_TRUE(ended);
  EXPECT_GE(answered, 1);
  EXPECT_TRUE(waitFor([&] { return statusOf(client, id) == "finished"; }, 10.0))
      << statusOf(client, id);

  const json report = bodyOf(client.Get((run + "/report").c_str()));
  ASSERT_EQ(report["trials"].size(), 1u) << report.dump();
  const json& parts = report["trials"][0]["parts"];
  ASSERT_FALSE(parts.empty());
  for (const json& part : parts) EXPECT_EQ(part["outcome"], "placed") << part.dump();
  EXPECT_EQ(report["summary"]["placed"], report["summary"]["total"]);

  // The store has the run, its trial, its parts and its events.
  ASSERT_TRUE(waitFor([&] { return server.store().run(id)->status == "finished"; }, 5.0));
  EXPECT_EQ(server.store().run(id)->trials, 1);
  EXPECT_EQ(server.store().parts(id).size(), parts.size());
  EXPECT_GT(server.store().eventCount(id), 0);
  // An ended run cannot be paused or stopped again.
  httplib::Result stop = client.Post((run + "/stop").c_str(), "", "application/json");
  ASSERT_TRUE(stop);
  EXPECT_EQ(stop->status, 409);
  EXPECT_EQ(errorOf(stop)["code"], "run_ended");
}

// Assist mode: the robot proposes each part's pose and a person only confirms it. The client
// here never clicks: it accepts what is proposed, after checking the proposal's overlay exists;
// a request for clicks (the robot found nothing it could resolve) goes to the simulated person.
TEST(HttpRun, AnAssistRunGoesToTheEndOnAcceptsAlone) {
  TestServer server;
  httplib::Client client = server.client();
  const std::string id = createRun(client, "assist");
  ASSERT_FALSE(id.empty());
  const std::string run = "/api/runs/" + id;
  EXPECT_EQ(bodyOf(client.Get(run.c_str()))["operator"], "assist");
  int accepted = 0, asked_for_clicks = 0;
  const bool ended = waitFor(
      [&] {
        const std::string status = statusOf(client, id);
        if (status != "running" && status != "created") return true;
        const json request = bodyOf(client.Get((run + "/operator").c_str()));
        if (!request.value("pending", false)) return false;
        if (!request.value("proposed", false)) {
          ++asked_for_clicks;
          client.Post((run + "/operator/auto").c_str(), "", "application/json");
          return false;
        }
        EXPECT_TRUE(request.value("awaiting_acceptance", false)) << request.dump();
        EXPECT_TRUE(request["last_outcome"].value("accepted", false)) << request.dump();
        httplib::Result overlay = client.Get((run + "/operator/overlay.png").c_str());
        EXPECT_TRUE(overlay && overlay->status == 200);
        httplib::Result accept =
            client.Post((run + "/operator/accept").c_str(), "", "application/json");
        if (accept && accept->status == 200) ++accepted;
        return false;
      },
      150.0);
  ASSERT_TRUE(ended);
  EXPECT_TRUE(waitFor([&] { return statusOf(client, id) == "finished"; }, 10.0));
  const json report = bodyOf(client.Get((run + "/report").c_str()));
  ASSERT_EQ(report["trials"].size(), 1u) << report.dump();
  EXPECT_EQ(report["summary"]["placed"], report["summary"]["total"]) << report.dump();
  // A person waits in real time, so the run's timing differs from a headless one; at most one
  // part may have needed the person's clicks (a fallback), every other one only an accept.
  EXPECT_LE(asked_for_clicks, 1);
  EXPECT_GE(accepted, 3);
  const json& trial = report["trials"][0];
  EXPECT_EQ(trial["self_initialisations"], accepted);
  EXPECT_EQ(trial["operator_fallbacks"], asked_for_clicks);
  EXPECT_EQ(trial["operator_requests"], accepted + asked_for_clicks);
}

TEST(HttpRun, StoppedRunsAreRecordedAndTheActiveRunLimitHolds) {
  const std::string db = tempPath("stop");
  std::string first;
  {
    TestServer server(db);  // at most 2 active runs
    httplib::Client client = server.client();
    first = createRun(client, "web", 1);
    const std::string second = createRun(client, "web", 2);
    ASSERT_FALSE(first.empty());
    ASSERT_FALSE(second.empty());
    httplib::Result third =
        client.Post("/api/runs", "{\"scenario\": \"mini\"}", "application/json");
    ASSERT_TRUE(third);
    EXPECT_EQ(third->status, 409);
    EXPECT_EQ(errorOf(third)["code"], "too_many_runs");
    for (const std::string& id : {first, second}) {
      httplib::Result stop =
          client.Post(("/api/runs/" + id + "/stop").c_str(), "", "application/json");
      ASSERT_TRUE(stop);
      EXPECT_EQ(stop->status, 200) << stop->body;
    }
    EXPECT_TRUE(waitFor([&] { return statusOf(client, first) == "stopped"; }, 20.0));
    EXPECT_TRUE(waitFor([&] { return server.store().run(second)->status == "stopped"; }, 20.0));
    // A slot is free again.
    const std::string fourth = createRun(client, "auto", 4);
    EXPECT_FALSE(fourth.empty());
  }  // the server stops its last run on the way out
  TestServer restarted(db);
  httplib::Client client = restarted.client();
  const json runs = bodyOf(client.Get("/api/runs"))["runs"];
  ASSERT_EQ(runs.size(), 3u);
  for (const json& run : runs) {
    EXPECT_TRUE(run["status"] == "stopped" || run["status"] == "finished") << run.dump();
    EXPECT_EQ(run["live"], false);
  }
  httplib::Result report = client.Get(("/api/runs/" + first + "/report").c_str());
  ASSERT_TRUE(report);
  EXPECT_EQ(report->status, 200);
  EXPECT_TRUE(bodyOf(report).contains("summary"));
}

// Hostile input, row 3 on the operator's clicks: numbers outside a double's range were 500; now
// 422 `invalid_value` naming the number's JSON path, before the request is looked at.
TEST(HttpRun, OutOfRangeNumbersInOperatorClicksAre422NamingTheField) {
  TestServer server;
  httplib::Client client = server.client();
  const std::string id = createRun(client, "web");
  ASSERT_FALSE(id.empty());
  const std::string points_url = "/api/runs/" + id + "/operator/points";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{\"frame\": 1e400, \"points\": []}", "/frame"},
      {"{\"frame\": " + std::string(5000, '7') + ", \"points\": []}", "/frame"},
      {"{\"frame\": 1, \"points\": [{\"u\": 1e400, \"v\": 1}]}", "/points/0/u"},
      {"{\"frame\": 1, \"points\": [{\"u\": 1, \"v\": 2}, {\"u\": 3, \"v\": -1e400}]}",
       "/points/1/v"},
  };
  for (const auto& [body, where] : cases) {
    httplib::Result result = client.Post(points_url.c_str(), body, "application/json");
    ASSERT_TRUE(result) << body.substr(0, 80);
    EXPECT_EQ(result->status, 422) << body.substr(0, 80) << " -> " << result->body.substr(0, 300);
    const json error = errorOf(result);
    EXPECT_EQ(error["code"], "invalid_value") << result->body.substr(0, 300);
    EXPECT_EQ(error["where"], where) << body.substr(0, 80);
  }
  httplib::Result stop = client.Post(("/api/runs/" + id + "/stop").c_str(), "", "application/json");
  ASSERT_TRUE(stop);
  EXPECT_EQ(stop->status, 200) << stop->body;
}

// Hostile input, row 4: 48 pool threads, each held by an event stream or by a client that never
// finishes its request line, and the server stopped answering, token or not. Now one client
// address holds at most 8 streams (the 9th is 429), a request's headers must keep coming (5 s
// read timeout), and the pool grows with the connections, so /api/health answers at once.
TEST(HttpRun, HeldEventStreamsAndSlowClientsLeaveTheServerAnswering) {
  TestServer server;
  httplib::Client client = server.client();
  const std::string id = createRun(client, "web");
  ASSERT_FALSE(id.empty());
  const std::string events = "GET /api/runs/" + id + "/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
  std::vector<std::unique_ptr<RawConnection>> streams;
  int open = 0;
  int refused = 0;
  for (int i = 0; i < 20; ++i) {
    auto stream = std::make_unique<RawConnection>(server.port(), 3.0);
    ASSERT_TRUE(stream->connected()) << "stream " << i << ": " << std::strerror(stream->error());
    ASSERT_TRUE(stream->send(events));
    const std::string head = stream->readUntil("\r\n\r\n");
    const int status = rawStatus(head);
    if (status == 200) {
      ++open;
      EXPECT_EQ(rawHeader(head, "Content-Type"), "text/event-stream") << head;
    } else if (status == 429) {
      ++refused;
      const std::string answer = stream->readUntil("}}");
      EXPECT_EQ(rawError(answer)["code"], "too_many_streams") << answer;
      EXPECT_FALSE(rawHeader(answer, "Retry-After").empty()) << answer;
    } else {
      ADD_FAILURE() << "stream " << i << ": " << head;
    }
    streams.push_back(std::move(stream));
  }
  EXPECT_EQ(open, 8);
  EXPECT_EQ(refused, 12);

  // 60 clients that send part of a request line and then nothing.
  std::vector<std::unique_ptr<RawConnection>> slow;
  for (int i = 0; i < 60; ++i) {
    auto connection = std::make_unique<RawConnection>(server.port(), 1.0);
    ASSERT_TRUE(connection->connected())
        << "slow client " << i << ": " << std::strerror(connection->error());
    connection->send("GET /api/heal");
    slow.push_back(std::move(connection));
  }
  httplib::Client health_client("127.0.0.1", server.port());
  health_client.set_connection_timeout(1, 0);
  health_client.set_read_timeout(1, 0);
  const auto start = std::chrono::steady_clock::now();
  httplib::Result health = health_client.Get("/api/health");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(health) << "/api/health did not answer within 1 s";
  EXPECT_EQ(health->status, 200);
  EXPECT_LT(seconds, 1.0);

  // Closed streams give their places back (the stream notices within its 500 ms wait).
  streams.clear();
  slow.clear();
  EXPECT_TRUE(waitFor(
      [&] {
        std::vector<std::unique_ptr<RawConnection>> again;
        for (int i = 0; i < 8; ++i) {
          auto stream = std::make_unique<RawConnection>(server.port(), 3.0);
          if (!stream->send(events) || rawStatus(stream->readUntil("\r\n\r\n")) != 200) {
            return false;
          }
          again.push_back(std::move(stream));
        }
        return true;
      },
      5.0));
  httplib::Result stop = client.Post(("/api/runs/" + id + "/stop").c_str(), "", "application/json");
  ASSERT_TRUE(stop);
  EXPECT_EQ(stop->status, 200) << stop->body;
}

}  // namespace
}  // namespace evb::server::testing
