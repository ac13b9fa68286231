// A server under load keeps serving: 100 clients watching a live run's event stream (from 13
// loopback addresses, as the per-client cap of 8 streams expects many clients, not one), 20 API
// clients polling the run's state and the runs list, while /api/health is timed on fresh
// connections. Runs alone (RUN_SERIAL): health latency on 2 cores means nothing next to a mission.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "tests/server/server_fixture.h"

namespace evb::server::testing {
namespace {

constexpr int kStreamClients = 100;
constexpr int kApiClients = 20;
constexpr double kLoadSeconds = 8.0;

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const std::size_t index =
      std::min(values.size() - 1, static_cast<std::size_t>(p * static_cast<double>(values.size())));
  return values[index];
}

TEST(ServerLoad, HundredEventStreamsAndTwentyApiClientsLeaveHealthUnder200ms) {
  TestServer server;
  httplib::Client client = server.client();
  // A real-time run, as a person watches it: events flow at the pace the page sees.
  const json body = {
      {"scenario", "mini"}, {"seed", 1}, {"operator", "auto"}, {"realtime_factor", 1.0}};
  httplib::Result created = client.Post("/api/runs", body.dump(), "application/json");
  ASSERT_TRUE(created);
  ASSERT_EQ(created->status, 201) << created->body;
  const std::string id = bodyOf(created)["id"];
  const std::string events_request =
      "GET /api/runs/" + id + "/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";

  std::atomic<bool> stop{false};
  std::vector<int> stream_status(kStreamClients, 0);
  std::vector<std::size_t> stream_events(kStreamClients, 0);
  std::vector<std::thread> threads;
  for (int i = 0; i < kStreamClients; ++i) {
    threads.emplace_back([&, i] {
      const std::string source = "127.0.0." + std::to_string(2 + i / 8);
      RawConnection stream(server.port(), 1.0, source.c_str());
      if (!stream.connected() || !stream.send(events_request)) return;
      stream_status[static_cast<std::size_t>(i)] = rawStatus(stream.readUntil("\r\n\r\n"));
      while (!stop) {
        // Returns when a read has waited 1 s (the marker never comes); counts the messages.
        const std::string so_far = stream.readUntil(std::string(1, '\x01'));
        std::size_t messages = 0;
        for (std::size_t at = so_far.find("data:"); at != std::string::npos;
             at = so_far.find("data:", at + 5)) {
          ++messages;
        }
        stream_events[static_cast<std::size_t>(i)] = messages;
      }
    });
  }
  std::atomic<int> api_requests{0};
  std::atomic<int> api_failures{0};
  for (int i = 0; i < kApiClients; ++i) {
    threads.emplace_back([&, i] {
      httplib::Client api("127.0.0.1", server.port());
      api.set_read_timeout(5, 0);
      const std::string paths[] = {"/api/runs/" + id + "/state", "/api/runs", "/api/runs/" + id};
      for (int n = 0; !stop; ++n) {
        httplib::Result result = api.Get(paths[(i + n) % 3].c_str());
        ++api_requests;
        if (!result || result->status != 200) ++api_failures;
      }
    });
  }

  std::vector<double> health_ms;
  int health_failures = 0;
  const auto start = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // every client connected
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() <
         kLoadSeconds) {
    const auto sent = std::chrono::steady_clock::now();
    const std::string answer = rawExchange(
        server.port(), "GET /api/health HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n",
        2.0);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - sent).count();
    if (rawStatus(answer) == 200) {
      health_ms.push_back(ms);
    } else {
      ++health_failures;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  stop = true;
  for (std::thread& thread : threads) thread.join();

  const int streams_ok =
      static_cast<int>(std::count(stream_status.begin(), stream_status.end(), 200));
  const int streams_fed = static_cast<int>(std::count_if(stream_events.begin(), stream_events.end(),
                                                         [](std::size_t n) { return n > 0; }));
  const double p50 = percentile(health_ms, 0.50);
  const double p99 = percentile(health_ms, 0.99);
  std::printf(
      "load: %d/%d event streams open, %d fed; %d API requests (%.0f/s), %d failed; health "
      "%zu answers, p50 %.1f ms, p99 %.1f ms, max %.1f ms, %d failed\n",
      streams_ok, kStreamClients, streams_fed, api_requests.load(),
      api_requests.load() / kLoadSeconds, api_failures.load(), health_ms.size(), p50, p99,
      health_ms.empty() ? 0.0 : *std::max_element(health_ms.begin(), health_ms.end()),
      health_failures);
  EXPECT_EQ(streams_ok, kStreamClients);
  EXPECT_EQ(streams_fed, kStreamClients);
  EXPECT_EQ(api_failures.load(), 0);
  EXPECT_GT(api_requests.load(), kApiClients);
  EXPECT_EQ(health_failures, 0);
  EXPECT_GT(health_ms.size(), 100u);
  EXPECT_LT(p99, 200.0);

  httplib::Result stopped =
      client.Post(("/api/runs/" + id + "/stop").c_str(), "", "application/json");
  ASSERT_TRUE(stopped);
  EXPECT_EQ(stopped->status, 200) << stopped->body;
}

}  // namespace
}  // namespace evb::server::testing
