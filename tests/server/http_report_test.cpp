// `GET /api/report`: the grouped statistics of `evbsort report` over the server's own store, on a
// real server, for trials whose figures the test knows.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/server/server_fixture.h"

namespace evb::server::testing {
namespace {

// One trial's report JSON: `placed` of two L-brackets, each placed one taking 30 s.
std::string trialJson(std::uint64_t seed, int placed, double sim_time_s, int requests) {
  json parts = json::array();
  for (int i = 0; i < 2; ++i) {
    parts.push_back({{"id", "l_bracket_" + std::to_string(i + 1)},
                     {"class", "l_bracket"},
                     {"outcome", i < placed ? "placed" : "dropped"},
                     {"attempts", 1},
                     {"time_s", 30.0}});
  }
  return json{
      {"seed", seed},
      {"sim_time_s", sim_time_s},
      {"wall_time_s", 5.0},
      {"operator_requests", requests},
      {"classes", {{"l_bracket", {{"placed", placed}, {"total", 2}, {"time_s", 30.0 * placed}}}}},
      {"parts", parts}}
      .dump();
}

struct Trial {
  std::uint64_t seed;
  int placed;
  double sim_time_s;
  int requests;
};

void addRun(ResultsStore& store, const std::string& scenario, const std::string& operator_mode,
            const std::string& tree, const std::vector<Trial>& trials) {
  RunRecord record;
  record.scenario = scenario;
  record.operator_mode = operator_mode;
  record.tree = tree;
  record.source = "run";
  for (const Trial& t : trials) record.seeds.push_back(t.seed);
  const std::string id = store.beginRun(record);
  for (std::size_t i = 0; i < trials.size(); ++i) {
    const Trial& t = trials[i];
    store.recordTrial(id, static_cast<int>(i) + 1,
                      trialJson(t.seed, t.placed, t.sim_time_s, t.requests));
  }
  store.finishRun(id, "finished", "");
}

TEST(HttpReport, GroupsTheStoresTrialsWithWilsonIntervalsAndSpreads) {
  TestServer server;
  addRun(server.store(), "mini", "sim", "", {{1, 2, 100.0, 3}, {2, 1, 110.0, 5}});
  addRun(server.store(), "mini", "none", "", {{3, 0, 90.0, 0}});
  addRun(server.store(), "case_a", "sim", "brackets_only", {{4, 2, 200.0, 1}});
  httplib::Client client = server.client();

  const httplib::Result result = client.Get("/api/report?by=scenario,operator");
  ASSERT_TRUE(result);
  ASSERT_EQ(result->status, 200) << result->body;
  const json body = bodyOf(result);
  EXPECT_EQ(body["by"], json({"scenario", "operator"}));
  EXPECT_EQ(body["trials"], 4);
  EXPECT_NE(std::find(body["fields"].begin(), body["fields"].end(), "tree"), body["fields"].end());
  const json& groups = body["groups"];
  ASSERT_EQ(groups.size(), 3u);  // in the order they first ran
  EXPECT_EQ(groups[0]["group"], json({{"scenario", "mini"}, {"operator", "sim"}}));
  EXPECT_EQ(groups[1]["group"], json({{"scenario", "mini"}, {"operator", "none"}}));
  EXPECT_EQ(groups[2]["group"], json({{"scenario", "case_a"}, {"operator", "sim"}}));

  const json& mini = groups[0];
  EXPECT_EQ(mini["trials"], 2);
  EXPECT_EQ(mini["placed"], 3);
  EXPECT_EQ(mini["total"], 4);
  EXPECT_DOUBLE_EQ(mini["success_rate"].get<double>(), 0.75);
  // Wilson's 95% interval of 3 of 4: 0.3006 - 0.9544.
  EXPECT_NEAR(mini["success_ci95"][0].get<double>(), 0.300636, 1e-6);
  EXPECT_NEAR(mini["success_ci95"][1].get<double>(), 0.954414, 1e-6);
  EXPECT_DOUBLE_EQ(mini["trial_time_s"]["mean"].get<double>(), 105.0);
  EXPECT_DOUBLE_EQ(mini["trial_time_s"]["median"].get<double>(), 105.0);
  EXPECT_NEAR(mini["trial_time_s"]["std"].get<double>(), 7.0710678, 1e-6);  // sample std
  EXPECT_EQ(mini["placed_part_time_s"]["n"], 3);
  EXPECT_DOUBLE_EQ(mini["placed_part_time_s"]["mean"].get<double>(), 30.0);
  EXPECT_DOUBLE_EQ(mini["operator_requests"]["mean"].get<double>(), 4.0);
  EXPECT_EQ(mini["classes"]["l_bracket"]["placed"], 3);
  EXPECT_DOUBLE_EQ(mini["classes"]["l_bracket"]["time_s"]["median"].get<double>(), 45.0);

  // Nothing placed: the interval starts at 0 and is not empty.
  EXPECT_EQ(groups[1]["placed"], 0);
  EXPECT_DOUBLE_EQ(groups[1]["success_ci95"][0].get<double>(), 0.0);
  EXPECT_NEAR(groups[1]["success_ci95"][1].get<double>(), 0.657628, 1e-6);
  EXPECT_NEAR(groups[2]["success_ci95"][0].get<double>(), 0.342372, 1e-6);
  EXPECT_DOUBLE_EQ(groups[2]["success_ci95"][1].get<double>(), 1.0);

  // By tree: the scenario's own tree reads as "default".
  const json by_tree = bodyOf(client.Get("/api/report?by=tree"));
  ASSERT_EQ(by_tree["groups"].size(), 2u);
  EXPECT_EQ(by_tree["groups"][0]["group"]["tree"], "default");
  EXPECT_EQ(by_tree["groups"][0]["trials"], 3);
  EXPECT_NEAR(by_tree["groups"][0]["success_ci95"][0].get<double>(), 0.187613, 1e-6);
  EXPECT_EQ(by_tree["groups"][1]["group"]["tree"], "brackets_only");
  // No field: one group of every trial; no parameter: scenario and operator, as the CLI.
  const json one = bodyOf(client.Get("/api/report?by="));
  ASSERT_EQ(one["groups"].size(), 1u);
  EXPECT_EQ(one["groups"][0]["trials"], 4);
  EXPECT_EQ(one["groups"][0]["placed"], 5);
  EXPECT_EQ(bodyOf(client.Get("/api/report"))["by"], json({"scenario", "operator"}));
}

TEST(HttpReport, AnUnknownGroupFieldIs400NamingIt) {
  TestServer server;
  const httplib::Result result = server.client().Get("/api/report?by=scenario,colour");
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, 400);
  const json error = errorOf(result);
  EXPECT_EQ(error["code"], "invalid_value");
  EXPECT_EQ(error["where"], "?by");
  EXPECT_NE(error["message"].get<std::string>().find("'colour'"), std::string::npos)
      << error["message"];
  // The answer lists the fields there are.
  EXPECT_NE(error["message"].get<std::string>().find("tree"), std::string::npos);
  EXPECT_EQ(server.client().Post("/api/report")->status, 405);
}

TEST(HttpReport, AStoreWithoutTrialsHasNoGroups) {
  TestServer server;
  const json body = bodyOf(server.client().Get("/api/report?by=scenario"));
  EXPECT_EQ(body["trials"], 0);
  EXPECT_TRUE(body["groups"].is_array());
  EXPECT_TRUE(body["groups"].empty());
}

}  // namespace
}  // namespace evb::server::testing
