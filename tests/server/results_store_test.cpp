// The SQLite results store: rows survive reopening, unfinished runs read as interrupted, a killed
// writer keeps what it committed, reports are rebuilt from parts, summaries have the right numbers.
#include "server/store/results_store.h"

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <filesystem>
#include <nlohmann/json.hpp>

namespace evb::server {
namespace {

using nlohmann::json;

std::string freshDb(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::path(testing::TempDir()) / ("evb_store_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path path = dir / (name + ".db");
  for (const char* suffix : {"", "-wal", "-shm"}) {
    std::filesystem::remove(path.string() + suffix);
  }
  return path.string();
}

RunRecord record(const std::string& scenario, std::uint64_t seed) {
  RunRecord r;
  r.scenario = scenario;
  r.seeds = {seed};
  r.operator_mode = "auto";
  r.source = "run";
  return r;
}

TEST(ResultsStore, RunsEventsAndPartsSurviveReopening) {
  const std::string path = freshDb("reopen");
  std::string id;
  {
    ResultsStore store(path);
    id = store.beginRun(record("mini", 7));
    EXPECT_EQ(id, "1");
    store.updateProgress(id, "running", 12.5, 1.5, 1, 3);
    std::vector<StoredEvent> events;
    for (int i = 1; i <= 250; ++i) {
      events.push_back({static_cast<std::uint64_t>(i), 0, 0.1 * i, "status",
                        json{{"uid", i % 7}, {"to", "RUNNING"}}.dump()});
    }
    store.appendEvents(id, events);
    store.appendEvents(id, {events.front()});  // a repeated sequence is ignored
    store.recordPart(id, {0, "battery_module_1", "battery_module", "placed", 1, 41.0});
    store.finishRun(id, "finished", "");
  }
  ResultsStore store(path);
  const std::vector<StoredRun> runs = store.listRuns();
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].id, id);
  EXPECT_EQ(runs[0].record.scenario, "mini");
  ASSERT_EQ(runs[0].record.seeds.size(), 1u);
  EXPECT_EQ(runs[0].record.seeds[0], 7u);
  EXPECT_EQ(runs[0].status, "finished");
  EXPECT_DOUBLE_EQ(runs[0].sim_time_s, 12.5);
  EXPECT_EQ(runs[0].parts_placed, 1);
  EXPECT_EQ(runs[0].parts_total, 3);
  EXPECT_FALSE(runs[0].finished_at.empty());
  EXPECT_EQ(store.eventCount(id), 250);
  const std::vector<StoredEvent> after = store.events(id, 240, 100);
  ASSERT_EQ(after.size(), 10u);
  EXPECT_EQ(after.front().sequence, 241u);
  EXPECT_NEAR(after.front().sim_time_s, 24.1, 1e-9);
  EXPECT_EQ(json::parse(after.back().json)["uid"], 250 % 7);
  ASSERT_EQ(store.parts(id).size(), 1u);
  EXPECT_EQ(store.parts(id)[0].outcome, "placed");
  // Ids keep counting after a restart.
  EXPECT_EQ(store.beginRun(record("case_a", 1)), "2");
  EXPECT_EQ(store.listRuns().front().id, "2");
}

TEST(ResultsStore, RunsLeftRunningByAnEarlierProcessReadAsInterrupted) {
  const std::string path = freshDb("interrupted");
  {
    ResultsStore store(path);
    const std::string running = store.beginRun(record("mini", 1));
    store.updateProgress(running, "running", 3.0, 1.0, 0, 3);
    const std::string done = store.beginRun(record("mini", 2));
    store.finishRun(done, "stopped", "");
  }
  ResultsStore store(path);
  EXPECT_EQ(store.run("1")->status, "interrupted");
  EXPECT_EQ(store.run("2")->status, "stopped");
  EXPECT_FALSE(store.run("3"));
  EXPECT_FALSE(store.run("abc"));
  EXPECT_FALSE(store.run("-1"));
}

// Opening a store (`evbsort runs list` while a server runs) must not mark the runs of a process
// that is still running: only runs whose process is gone are interrupted.
TEST(ResultsStore, RunsOfALiveProcessKeepTheirStatusWhenAnotherOpensTheStore) {
  const std::string path = freshDb("live");
  int ready[2];
  ASSERT_EQ(pipe(ready), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(ready[0]);
    ResultsStore store(path);
    const std::string id = store.beginRun(record("case_a", 1));
    store.updateProgress(id, "running", 10.0, 1.0, 0, 23);
    const char byte = 1;
    if (write(ready[1], &byte, 1) != 1) _exit(1);
    for (;;) pause();  // until the test kills it
  }
  close(ready[1]);
  char byte = 0;
  ASSERT_EQ(read(ready[0], &byte, 1), 1);
  close(ready[0]);
  {
    ResultsStore reader(path);
    EXPECT_EQ(reader.run("1")->status, "running") << "its process is alive";
  }
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ResultsStore after(path);
  EXPECT_EQ(after.run("1")->status, "interrupted") << "its process is gone";
}

TEST(ResultsStore, ARunIsLiveWhileTheStoreThatBeganItIsOpenInThisProcess) {
  const std::string path = freshDb("same_process");
  auto writer = std::make_unique<ResultsStore>(path);
  const std::string id = writer->beginRun(record("mini", 1));
  writer->updateProgress(id, "running", 1.0, 1.0, 0, 4);
  EXPECT_EQ(ResultsStore(path).run(id)->status, "running");
  writer.reset();
  EXPECT_EQ(ResultsStore(path).run(id)->status, "interrupted");
}

TEST(ResultsStore, ARunningRunWithNoOwnerRecordedReadsAsInterrupted) {
  // As an older build left it: a running row and no owner.
  const std::string path = freshDb("no_owner");
  { ResultsStore create(path); }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db,
                         "INSERT INTO runs (scenario, seeds, operator, realtime_factor, "
                         "operator_faults, source, status, created_at) VALUES ('mini', '[1]', "
                         "'sim', 0, 0, 'run', 'running', '2026-01-01T00:00:00Z')",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  EXPECT_EQ(ResultsStore(path).run("1")->status, "interrupted");
}

TEST(ResultsStore, AKilledWriterLosesNothingItCommitted) {
  const std::string path = freshDb("killed");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ResultsStore store(path);
    const std::string id = store.beginRun(record("case_a", 3));
    store.updateProgress(id, "running", 100.0, 10.0, 2, 23);
    std::vector<StoredEvent> events;
    for (int i = 1; i <= 40; ++i)
      events.push_back({static_cast<std::uint64_t>(i), 0, 1.0 * i, "log", "{}"});
    store.appendEvents(id, events);
    store.recordPart(id, {0, "cover_plate_a_1", "cover_plate_a", "placed", 1, 50.0});
    store.recordPart(id, {0, "cover_plate_a_2", "cover_plate_a", "dropped", 3, 80.0});
    // Die without closing the connection or checkpointing the WAL, as a killed server would.
    std::raise(SIGKILL);
  }
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  ResultsStore store(path);
  const std::optional<StoredRun> run = store.run("1");
  ASSERT_TRUE(run);
  EXPECT_EQ(run->status, "interrupted");
  EXPECT_EQ(run->parts_placed, 2);
  EXPECT_EQ(store.eventCount("1"), 40);
  // The report is rebuilt from the recorded parts.
  const json report = json::parse(*store.runReport("1"));
  ASSERT_EQ(report["trials"].size(), 1u);
  EXPECT_EQ(report["trials"][0]["parts"].size(), 2u);
  EXPECT_EQ(report["trials"][0]["classes"]["cover_plate_a"]["placed"], 1);
  EXPECT_EQ(report["trials"][0]["classes"]["cover_plate_a"]["total"], 2);
  EXPECT_EQ(report["summary"]["placed"], 1);
  EXPECT_DOUBLE_EQ(report["summary"]["success_rate"].get<double>(), 0.5);
}

TEST(ResultsStore, TrialsAndFinalReportAreStoredAsGiven) {
  ResultsStore store(":memory:");
  const std::string id = store.beginRun(record("mini", 1));
  const json trial = {
      {"seed", 1},
      {"sim_time_s", 300.0},
      {"wall_time_s", 20.0},
      {"operator_time_s", 12.0},
      {"classes", {{"l_bracket", {{"placed", 2}, {"total", 2}, {"time_s", 120.0}}}}},
      {"parts",
       {{{"id", "l_bracket_1"},
         {"class", "l_bracket"},
         {"outcome", "placed"},
         {"attempts", 1},
         {"time_s", 55.0}},
        {{"id", "l_bracket_2"},
         {"class", "l_bracket"},
         {"outcome", "placed"},
         {"attempts", 2},
         {"time_s", 65.0}}}}};
  store.recordTrial(id, 0, trial.dump());
  EXPECT_EQ(store.run(id)->trials, 1);
  ASSERT_EQ(store.parts(id).size(), 2u);
  EXPECT_EQ(store.parts(id)[1].attempts, 2);
  const std::string report =
      summarizeReport(json{{"scenario", "mini"}, {"seeds", {1}}, {"trials", {trial}}}.dump());
  store.finishRun(id, "finished", report);
  EXPECT_EQ(json::parse(*store.runReport(id)), json::parse(report));
  store.deleteRun(id);
  EXPECT_FALSE(store.run(id));
  EXPECT_TRUE(store.parts(id).empty());
}

TEST(ResultsStore, SummaryGivesSuccessRateMeanAndSampleStd) {
  json report = {{"scenario", "case_a"}, {"seeds", {1, 2, 3}}, {"trials", json::array()}};
  const double times[] = {100.0, 110.0, 130.0};
  const int placed[] = {8, 7, 8};
  for (int i = 0; i < 3; ++i) {
    report["trials"].push_back(
        {{"seed", i + 1},
         {"sim_time_s", 600.0 + 60.0 * i},
         {"classes",
          {{"battery_module", {{"placed", placed[i]}, {"total", 8}, {"time_s", times[i]}}}}}});
  }
  const json summary = json::parse(summarizeReport(report.dump()))["summary"];
  EXPECT_EQ(summary["placed"], 23);
  EXPECT_EQ(summary["total"], 24);
  EXPECT_NEAR(summary["success_rate"].get<double>(), 23.0 / 24.0, 1e-12);
  EXPECT_NEAR(summary["sim_time_s_mean"].get<double>(), 660.0, 1e-9);
  const json& c = summary["classes"]["battery_module"];
  EXPECT_NEAR(c["time_s_mean"].get<double>(), 340.0 / 3.0, 1e-9);
  // Sample std of {100, 110, 130}: sqrt(((-13.33)^2 + (-3.33)^2 + 16.67^2) / 2) = 15.2753
  EXPECT_NEAR(c["time_s_std"].get<double>(), 15.2753, 1e-4);
}

TEST(ResultsStore, AnUnopenablePathIsAnErrorNamingIt) {
  try {
    ResultsStore store("/nonexistent-dir/x/evbsort.db");
    FAIL() << "opened a store in a missing folder";
  } catch (const StoreError& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent-dir/x/evbsort.db"), std::string::npos);
  }
}

TEST(ResultsStore, APartsFailureReasonIsStoredAndListedTotalsCoverEveryTrial) {
  const std::string path = freshDb("reasons");
  ResultsStore store(path);
  RunRecord two = record("mini", 1);
  two.seeds = {1, 2};
  const std::string id = store.beginRun(two);
  const auto trial = [](std::uint64_t seed, double sim_s, const char* outcome) {
    return json{{"seed", seed},
                {"sim_time_s", sim_s},
                {"parts",
                 {{{"id", "battery_module_1"},
                   {"class", "battery_module"},
                   {"outcome", "placed"},
                   {"attempts", 1},
                   {"time_s", 30.0}},
                  {{"id", "l_bracket_1"},
                   {"class", "l_bracket"},
                   {"outcome", outcome},
                   {"attempts", 2},
                   {"failure_reason", std::string(outcome) == "placed" ? "" : "Grasp: no_ik"},
                   {"failure_attempt", std::string(outcome) == "placed" ? 0 : 2},
                   {"time_s", 0.0}}}}}
        .dump();
  };
  store.recordTrial(id, 0, trial(1, 300.0, "placed"));
  store.updateProgress(id, "running", 100.0, 5.0, 0, 2);  // the second trial's progress
  store.recordTrial(id, 1, trial(2, 500.0, "not_grasped"));
  store.finishRun(id, "finished", "");

  const std::vector<StoredPart> parts = store.parts(id);
  ASSERT_EQ(parts.size(), 4u);
  EXPECT_EQ(parts[3].part_id, "l_bracket_1");
  EXPECT_EQ(parts[3].failure_reason, "Grasp: no_ik");
  EXPECT_EQ(parts[3].failure_attempt, 2);
  EXPECT_EQ(parts[1].failure_reason, "");
  const std::vector<StoredRun> runs = store.listRuns();
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].trials, 2);
  EXPECT_EQ(runs[0].trials_placed, 3);
  EXPECT_EQ(runs[0].trials_total, 4);
  EXPECT_DOUBLE_EQ(runs[0].trials_sim_time_s_mean, 400.0);
  // A report rebuilt from the parts carries the reason too.
  const json report = json::parse(store.runReport(id).value_or("{}"));
  EXPECT_NE(report.dump().find("Grasp: no_ik"), std::string::npos);
}

TEST(ResultsStore, AStoreWrittenBeforePartsHadReasonsOpensAndKeepsItsParts) {
  const std::string path = freshDb("old_schema");
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    // The parts table as the first stores wrote it.
    ASSERT_EQ(sqlite3_exec(db,
                           "CREATE TABLE parts (run_id INTEGER NOT NULL, trial INTEGER NOT NULL, "
                           "part_id TEXT NOT NULL, class TEXT NOT NULL, outcome TEXT NOT NULL, "
                           "attempts INTEGER NOT NULL, time_s REAL NOT NULL, PRIMARY KEY "
                           "(run_id, trial, part_id));"
                           "INSERT INTO parts VALUES (1, 0, 'l_bracket_1', 'l_bracket', "
                           "'not_grasped', 3, 0.0);",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  ResultsStore store(path);
  const std::vector<StoredPart> parts = store.parts("1");
  ASSERT_EQ(parts.size(), 1u);
  EXPECT_EQ(parts[0].outcome, "not_grasped");
  EXPECT_EQ(parts[0].failure_reason, "");
  const std::string id = store.beginRun(record("mini", 3));
  store.recordPart(id, {0, "cover_plate_a_1", "cover_plate_a", "dropped", 1, 0.0, "place: x", 1});
  bool found = false;
  for (const StoredPart& part : store.parts(id)) {
    if (part.part_id != "cover_plate_a_1") continue;
    found = true;
    EXPECT_EQ(part.failure_reason, "place: x");
    EXPECT_EQ(part.failure_attempt, 1);
  }
  EXPECT_TRUE(found);
}

TEST(ResultsStore, AnInterruptedTrialCountsItsPartsInTheListAndTheReportButNotItsTimes) {
  ResultsStore store(":memory:");
  RunRecord three = record("mini", 7);
  three.seeds = {7, 8, 9};
  const std::string id = store.beginRun(three);
  const json ended = {
      {"seed", 7},
      {"sim_time_s", 200.0},
      {"classes", {{"l_bracket", {{"placed", 2}, {"total", 2}, {"time_s", 90.0}}}}},
      {"parts",
       {{{"id", "l_bracket_1"}, {"class", "l_bracket"}, {"outcome", "placed"}, {"time_s", 40.0}},
        {{"id", "l_bracket_2"}, {"class", "l_bracket"}, {"outcome", "placed"}, {"time_s", 50.0}}}}};
  store.recordTrial(id, 1, ended.dump());
  // Trial 2 as a live recorder leaves it when its process dies: every part listed, one placed.
  store.recordPart(id, {2, "l_bracket_1", "l_bracket", "unfinished"});
  store.recordPart(id, {2, "l_bracket_2", "l_bracket", "unfinished"});
  store.recordPart(id, {2, "l_bracket_1", "l_bracket", "placed"});
  store.updateProgress(id, "running", 30.0, 2.0, 1, 2);

  const std::optional<StoredRun> run = store.run(id);
  ASSERT_TRUE(run);
  EXPECT_EQ(run->trials, 1);
  EXPECT_EQ(run->trials_placed, 3);
  EXPECT_EQ(run->trials_total, 4);
  const json report = json::parse(*store.runReport(id));
  ASSERT_EQ(report["trials"].size(), 2u);
  EXPECT_EQ(report["trials"][1]["seed"], 8);  // trial 2 ran the run's second seed
  EXPECT_TRUE(report["trials"][1]["partial"].get<bool>());
  EXPECT_EQ(report["summary"]["placed"], 3);
  EXPECT_EQ(report["summary"]["total"], 4);
  // The cut-short trial's 30 s and its zero part times stay out of the means.
  EXPECT_DOUBLE_EQ(report["summary"]["sim_time_s_mean"].get<double>(), 200.0);
  EXPECT_DOUBLE_EQ(report["summary"]["classes"]["l_bracket"]["time_s_mean"].get<double>(), 90.0);
}

}  // namespace
}  // namespace evb::server
