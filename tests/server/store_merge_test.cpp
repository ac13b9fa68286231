// Merging stores and the statistics of `evbsort report`: each trial once, disagreements named,
// Wilson intervals and spreads as textbooks give them.
#include "server/store/store_merge.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "server/store/results_store.h"
#include "server/store/trial_statistics.h"

namespace evb::server {
namespace {

using nlohmann::json;

std::string trialJson(std::uint64_t seed, int placed, double sim_time_s, double wall_time_s) {
  json parts = json::array();
  for (int i = 0; i < 2; ++i) {
    parts.push_back({{"id", "l_bracket_" + std::to_string(i + 1)},
                     {"class", "l_bracket"},
                     {"outcome", i < placed ? "placed" : "dropped"},
                     {"attempts", 1},
                     {"time_s", 30.0 + i}});
  }
  return json{{"seed", seed},
              {"sim_time_s", sim_time_s},
              {"wall_time_s", wall_time_s},
              {"operator_requests", 3},
              {"classes", {{"l_bracket", {{"placed", placed}, {"total", 2}, {"time_s", 61.0}}}}},
              {"parts", parts}}
      .dump();
}

// A store with one finished run of `seeds` (each trial placing `placed` of 2).
void addRun(ResultsStore& store, const std::string& scenario, std::vector<std::uint64_t> seeds,
            int placed, double wall_time_s = 10.0) {
  RunRecord record;
  record.scenario = scenario;
  record.seeds = seeds;
  record.operator_mode = "auto";
  record.source = "run";
  const std::string id = store.beginRun(record);
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    store.recordTrial(
        id, static_cast<int>(i) + 1,
        trialJson(seeds[i], placed, 100.0 + static_cast<double>(seeds[i]), wall_time_s));
  }
  store.finishRun(id, "finished", "");
}

std::string tempStore(const std::string& name) {
  const std::string path = ::testing::TempDir() + name + "_" + std::to_string(::getpid()) + ".db";
  std::filesystem::remove(path);
  return path;
}

TEST(StoreMerge, EachTrialOnceAndTheSameTrialTwiceMustAgree) {
  const std::string a_path = tempStore("merge_a");
  const std::string b_path = tempStore("merge_b");
  {
    ResultsStore a(a_path);
    addRun(a, "mini", {1, 2}, 2);
    ResultsStore b(b_path);
    addRun(b, "mini", {2, 3}, 2, /*wall_time_s=*/99.0);  // seed 2 again, on a slower machine
    addRun(b, "case_a", {2}, 1);                         // another scenario: another trial
  }
  ResultsStore target(":memory:");
  MergeOutcome first = mergeStore(target, ResultsStore(a_path, StoreAccess::kReadOnly), "a");
  EXPECT_EQ(first.trials_added, 2);
  MergeOutcome second = mergeStore(target, ResultsStore(b_path, StoreAccess::kReadOnly), "b");
  EXPECT_EQ(second.trials_added, 2);        // mini seed 3 and case_a seed 2
  EXPECT_EQ(second.duplicates_skipped, 1);  // mini seed 2, wall time aside the same
  EXPECT_TRUE(second.disagreements.empty());
  // Merging the same store again adds nothing.
  MergeOutcome again = mergeStore(target, ResultsStore(b_path, StoreAccess::kReadOnly), "b");
  EXPECT_EQ(again.trials_added, 0);
  EXPECT_EQ(again.duplicates_skipped, 3);

  // The same trial with another result is named, and left out.
  const std::string c_path = tempStore("merge_c");
  {
    ResultsStore c(c_path);
    addRun(c, "mini", {3}, 1);
  }
  MergeOutcome clash = mergeStore(target, ResultsStore(c_path, StoreAccess::kReadOnly), "c.db");
  EXPECT_EQ(clash.trials_added, 0);
  ASSERT_EQ(clash.disagreements.size(), 1u);
  EXPECT_NE(clash.disagreements[0].find("c.db run 1 trial 1"), std::string::npos)
      << clash.disagreements[0];
  EXPECT_NE(clash.disagreements[0].find("seed 3"), std::string::npos) << clash.disagreements[0];

  // The merged runs renumber their trials from 1, with the seeds they kept.
  const std::vector<StoredRun> runs = target.listRuns();
  ASSERT_EQ(runs.size(), 3u);
  EXPECT_EQ(runs[1].record.seeds, (std::vector<std::uint64_t>{3}));  // b's mini run kept seed 3
  EXPECT_EQ(target.trials(runs[1].id).front().trial, 1);

  const std::vector<GroupStatistics> groups = trialStatistics(target, {"scenario"});
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groups[0].key.at("scenario"), "mini");
  EXPECT_EQ(groups[0].trials, 3);
  EXPECT_EQ(groups[0].placed, 6);
  EXPECT_DOUBLE_EQ(groups[0].trial_time_s.median, 102.0);
  EXPECT_EQ(groups[1].placed, 1);
  EXPECT_THROW(trialStatistics(target, {"colour"}), std::invalid_argument);
  for (const std::string& path : {a_path, b_path, c_path}) std::filesystem::remove(path);
}

TEST(TrialStatistics, WilsonIntervalsAndSpreadsMatchTheTextbook) {
  // Wilson score intervals at z = 1.96 (Newcombe 1998, table I style figures).
  const Interval none = wilsonInterval(0, 10);
  EXPECT_DOUBLE_EQ(none.low, 0.0);
  EXPECT_NEAR(none.high, 0.2775, 1e-4);
  const Interval all = wilsonInterval(10, 10);
  EXPECT_NEAR(all.low, 0.7225, 1e-4);
  EXPECT_DOUBLE_EQ(all.high, 1.0);
  const Interval half = wilsonInterval(5, 10);
  EXPECT_NEAR(half.low, 0.2366, 1e-4);
  EXPECT_NEAR(half.high, 0.7634, 1e-4);
  const Interval many = wilsonInterval(226, 230);
  EXPECT_NEAR(many.low, 0.9561, 1e-3);
  EXPECT_NEAR(many.high, 0.9932, 1e-3);
  EXPECT_DOUBLE_EQ(wilsonInterval(0, 0).high, 0.0);

  const Spread s = spreadOf({4.0, 1.0, 3.0, 2.0});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_NEAR(s.std, 1.2910, 1e-4);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
}

// Runs SQL on a store file behind the store's back (to make it look like another build's).
void execSql(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* message = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &message);
  EXPECT_EQ(rc, SQLITE_OK) << (message != nullptr ? message : "");
  sqlite3_free(message);
  sqlite3_close(db);
}

TEST(StoreMerge, CopiesEachTrialsPartsAndEventsAndKeepsTreeVariantsApart) {
  const std::string source_path = tempStore("merge_copy_source");
  const std::string target_path = tempStore("merge_copy_target");
  {
    ResultsStore source(source_path);
    addRun(source, "mini", {1, 2}, 2);
    std::vector<StoredEvent> events;
    for (int trial = 1; trial <= 2; ++trial) {
      for (int i = 0; i < 3 * trial; ++i) {
        events.push_back({static_cast<std::uint64_t>(events.size() + 1), trial, 0.5 * i, "status",
                          "{\"trial\":" + std::to_string(trial) + "}"});
      }
    }
    source.appendEvents("1", events);
    // The same scenario and seed on another tree is another trial, with other figures.
    RunRecord variant;
    variant.scenario = "mini";
    variant.seeds = {1};
    variant.operator_mode = "auto";
    variant.source = "campaign";
    variant.tree = "brackets_only";
    const std::string id = source.beginRun(variant);
    source.recordTrial(id, 1, trialJson(1, 1, 70.0, 5.0));
    source.finishRun(id, "finished", "");
  }
  int calls = 0;
  mergeStoreFiles(target_path, {source_path}, [&](const std::string& name, const MergeOutcome& o) {
    ++calls;
    EXPECT_EQ(name, source_path);
    EXPECT_EQ(o.trials_added, 3);
    EXPECT_TRUE(o.disagreements.empty());
  });
  EXPECT_EQ(calls, 1);
  EXPECT_FALSE(std::filesystem::exists(target_path + ".partial"));
  ResultsStore target(target_path);
  EXPECT_EQ(target.schemaVersion(), kStoreSchemaVersion);
  const std::vector<StoredRun> runs = target.listRuns();
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].record.tree, "brackets_only");  // newest first
  EXPECT_EQ(runs[1].record.tree, "");
  // Every trial's parts and events, numbered as in the merged run.
  EXPECT_EQ(target.parts(runs[1].id).size(), 4u);
  EXPECT_EQ(target.eventCount(runs[1].id), 9);
  int second_trial_events = 0;
  for (const StoredEvent& e : target.events(runs[1].id)) second_trial_events += e.trial == 2;
  EXPECT_EQ(second_trial_events, 6);
  // No report was stored: the store builds it from the merged trials.
  const nlohmann::json report = nlohmann::json::parse(*target.runReport(runs[1].id));
  EXPECT_EQ(report["trials"].size(), 2u);
  EXPECT_EQ(report["summary"]["placed"], 4);

  const std::vector<GroupStatistics> by_tree = trialStatistics(target, {"tree"});
  ASSERT_EQ(by_tree.size(), 2u);
  EXPECT_EQ(by_tree[0].key.at("tree"), "default");
  EXPECT_EQ(by_tree[1].key.at("tree"), "brackets_only");
  EXPECT_EQ(by_tree[1].placed, 1);
  // Merging the source again into the existing target adds nothing.
  mergeStoreFiles(target_path, {source_path}, [](const std::string&, const MergeOutcome& o) {
    EXPECT_EQ(o.trials_added, 0);
    EXPECT_EQ(o.duplicates_skipped, 3);
  });
  EXPECT_THROW(mergeStoreFiles(target_path, {target_path}, {}), StoreError);
  for (const std::string& path : {source_path, target_path}) std::filesystem::remove(path);
}

// Every row of a store file as text, the times the merge writes (created, finished) aside.
std::string contentOf(const std::string& path) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  std::string out;
  for (const char* sql :
       {"SELECT id, scenario, seeds, operator, realtime_factor, operator_faults, source, status, "
        "sim_time_s, wall_time_s, parts_placed, parts_total, failure, report, tree FROM runs "
        "ORDER BY id",
        "SELECT * FROM sqlite_sequence", "PRAGMA user_version",
        "SELECT * FROM trials ORDER BY run_id, trial",
        "SELECT * FROM parts ORDER BY run_id, trial, rowid",
        "SELECT * FROM events ORDER BY run_id, seq"}) {
    sqlite3_stmt* s = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db, sql, -1, &s, nullptr), SQLITE_OK) << sql;
    while (sqlite3_step(s) == SQLITE_ROW) {
      for (int c = 0; c < sqlite3_column_count(s); ++c) {
        const unsigned char* text = sqlite3_column_text(s, c);
        out += text != nullptr ? reinterpret_cast<const char*>(text) : "NULL";
        out += '|';
      }
      out += '\n';
    }
    sqlite3_finalize(s);
  }
  sqlite3_close(db);
  return out;
}

TEST(StoreMerge, ANewTargetTakenOverFromItsSourceHoldsWhatARowByRowMergeWrites) {
  const std::string source_path = tempStore("merge_whole_source");
  const std::string fast_path = tempStore("merge_whole_fast");
  const std::string rows_path = tempStore("merge_whole_rows");
  {
    ResultsStore source(source_path);
    addRun(source, "mini", {1, 2}, 2);
    // Trial 3 was cut short: a part and events, no trial row. Trial 4 has events only.
    source.recordPart("1", {3, "l_bracket_1", "l_bracket", "placed", 1, 30.0});
    std::vector<StoredEvent> events;
    for (int trial = 1; trial <= 4; ++trial) {
      for (int i = 0; i < trial + 1; ++i) {
        events.push_back({static_cast<std::uint64_t>(events.size() + 1), trial, 0.5 * i, "status",
                          "{\"trial\":" + std::to_string(trial) + "}"});
      }
    }
    source.appendEvents("1", events);
    // Run 2: seed 5 is new, seed 1 the same trial as run 1's first (agreeing), left out.
    addRun(source, "mini", {5, 1}, 2);
    source.appendEvents("2", {{1, 1, 0.0, "status", "{}"}, {2, 2, 0.0, "status", "{}"}});
    // Run 3 is still going: its one ended trial is merged.
    RunRecord live;
    live.scenario = "case_a";
    live.seeds = {7, 8};
    live.operator_mode = "sim";
    live.source = "run";
    const std::string id = source.beginRun(live);
    source.recordTrial(id, 1, trialJson(7, 1, 80.0, 4.0));
    source.updateProgress(id, "running", 12.0, 3.0, 1, 2);
  }
  // A target that exists (empty) is merged into row by row; a new one takes the source's file.
  { ResultsStore empty(rows_path); }
  std::vector<MergeOutcome> outcomes;
  const auto collect = [&](const std::string&, const MergeOutcome& o) { outcomes.push_back(o); };
  mergeStoreFiles(rows_path, {source_path}, collect);
  mergeStoreFiles(fast_path, {source_path}, collect);
  ASSERT_EQ(outcomes.size(), 2u);
  for (const MergeOutcome& o : outcomes) {
    EXPECT_EQ(o.runs_added, 3);
    EXPECT_EQ(o.trials_added, 4);
    EXPECT_EQ(o.duplicates_skipped, 1);
    EXPECT_EQ(o.unfinished_skipped, 1);
  }
  const std::string rows = contentOf(rows_path);
  EXPECT_EQ(contentOf(fast_path), rows);
  // The new target was taken over page by page: it has the source's page size (4 KiB, SQLite's
  // default), not the 16 KiB of a store a merge fills row by row.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2(fast_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* page_size = nullptr;
  sqlite3_prepare_v2(db, "PRAGMA page_size", -1, &page_size, nullptr);
  ASSERT_EQ(sqlite3_step(page_size), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(page_size, 0), 4096);
  sqlite3_finalize(page_size);
  sqlite3_close(db);
  // What both hold: the ended trials' parts and events only.
  ResultsStore merged(fast_path, StoreAccess::kReadOnly);
  EXPECT_EQ(merged.eventCount("1"), 2 + 3);
  EXPECT_EQ(merged.eventCount("2"), 1);
  EXPECT_EQ(merged.parts("1").size(), 4u);
  EXPECT_EQ(merged.run("3")->status, "running");
  EXPECT_EQ(merged.run("2")->record.seeds, (std::vector<std::uint64_t>{5}));
  // A new run added to the merged store gets the next id.
  {
    ResultsStore writable(fast_path);
    EXPECT_EQ(writable.beginRun(RunRecord{}), "4");
  }
  for (const std::string& path : {source_path, fast_path, rows_path}) {
    std::filesystem::remove(path);
  }
}

TEST(StoreMerge, ReadsAnOlderSchemaAndNamesANewerOne) {
  const std::string old_path = tempStore("merge_old_schema");
  const std::string new_path = tempStore("merge_new_schema");
  {
    ResultsStore old_store(old_path);
    addRun(old_store, "mini", {5}, 1);
    ResultsStore new_store(new_path);
    addRun(new_store, "mini", {6}, 1);
  }
  // The store of an earlier build: no tree column, no version.
  execSql(old_path, "ALTER TABLE runs DROP COLUMN tree; PRAGMA user_version = 0;");
  execSql(new_path, "PRAGMA user_version = 99;");
  ResultsStore target(":memory:");
  {
    const ResultsStore old_store(old_path, StoreAccess::kReadOnly);
    EXPECT_EQ(old_store.schemaVersion(), 1);
    EXPECT_EQ(old_store.listRuns().at(0).record.tree, "");
    EXPECT_EQ(mergeStore(target, old_store, "old.db").trials_added, 1);
  }
  const ResultsStore new_store(new_path, StoreAccess::kReadOnly);
  EXPECT_EQ(new_store.schemaVersion(), 99);
  try {
    mergeStore(target, new_store, "new.db");
    ADD_FAILURE() << "a store of a newer schema was merged";
  } catch (const StoreError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("new.db has schema version 99"), std::string::npos) << message;
    EXPECT_NE(message.find("version " + std::to_string(kStoreSchemaVersion)), std::string::npos)
        << message;
  }
  // Written to, the newer store is refused outright; the older one is upgraded.
  EXPECT_THROW(ResultsStore{new_path}, StoreError);
  EXPECT_EQ(ResultsStore(old_path).schemaVersion(), kStoreSchemaVersion);
  for (const std::string& path : {old_path, new_path}) std::filesystem::remove(path);
}

}  // namespace
}  // namespace evb::server
