// `evbsort runs export`: a stored run's tree events written as BehaviorTree.CPP's FileLogger2
// (.btlog) and SqliteLogger (.db3) logs, read back here by readers written from the formats'
// description, with the uids BehaviorTree.CPP would give the scenario's tree.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <tinyxml2.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "server/store/results_store.h"

namespace evb::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kRoot = EVB_SOURCE_ROOT;

fs::path tempDir() {
  const fs::path dir = fs::path(testing::TempDir()) / ("evb_bt_log_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir;
}

std::string readFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

struct Result {
  int code = -1;
  std::string err;
};

Result evbsort(const std::string& args) {
  const fs::path err = tempDir() / "stderr.txt";
  const std::string command =
      std::string(EVB_EVBSORT) + " --root " + kRoot + " " + args + " >/dev/null 2>" + err.string();
  const int status = std::system(command.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, readFile(err)};
}

// BehaviorTree.CPP's numbering of a tree file, worked out from the XML alone: every element in
// creation order (depth first, a SubTree before its body) numbered from 1, with the full path
// XMLParser gives it.
struct ExpectedNode {
  int uid = 0;
  std::string tag;  // the element's name (SubTree, Sequence, NavigateTo, ...)
  std::string path;
};
class ReferenceNumbering {
 public:
  explicit ReferenceNumbering(const fs::path& main_file) {
    const std::string main_id = load(main_file);
    instances.push_back("");
    walk(trees_.at(main_id)->FirstChildElement(), "", "");
  }
  std::vector<ExpectedNode> nodes;     // index uid - 1
  std::vector<std::string> instances;  // subtree instance names, main first

 private:
  std::string load(const fs::path& file) {
    docs_.push_back(std::make_unique<tinyxml2::XMLDocument>());
    EXPECT_EQ(docs_.back()->LoadFile(file.c_str()), tinyxml2::XML_SUCCESS) << file;
    const tinyxml2::XMLElement* root = docs_.back()->RootElement();
    for (const auto* inc = root->FirstChildElement("include"); inc != nullptr;
         inc = inc->NextSiblingElement("include")) {
      load(file.parent_path() / inc->Attribute("path"));
    }
    for (const auto* bt = root->FirstChildElement("BehaviorTree"); bt != nullptr;
         bt = bt->NextSiblingElement("BehaviorTree")) {
      trees_[bt->Attribute("ID")] = bt;
    }
    const char* main = root->Attribute("main_tree_to_execute");
    return main != nullptr ? main : "";
  }
  void walk(const tinyxml2::XMLElement* el, const std::string& prefix,
            const std::string& instance) {
    const std::string tag = el->Name();
    const char* id = el->Attribute("ID");
    const std::string type_id = id != nullptr ? id : tag;
    const char* name_attr = el->Attribute("name");
    const std::string name = name_attr != nullptr ? name_attr : type_id;
    const int uid = static_cast<int>(nodes.size()) + 1;
    nodes.push_back(
        {uid, tag, prefix + name + (name == type_id ? "::" + std::to_string(uid) : "")});
    if (tag == "SubTree") {
      const std::string sub = (instance.empty() ? "" : instance + "/") +
                              (name_attr != nullptr ? name : type_id + "::" + std::to_string(uid));
      instances.push_back(sub);
      walk(trees_.at(type_id)->FirstChildElement(), sub + "/", sub);
      return;
    }
    for (const auto* c = el->FirstChildElement(); c != nullptr; c = c->NextSiblingElement()) {
      walk(c, prefix, instance);
    }
  }
  std::vector<std::unique_ptr<tinyxml2::XMLDocument>> docs_;
  std::map<std::string, const tinyxml2::XMLElement*> trees_;
};

const std::vector<std::string> kStatusNames = {"IDLE", "RUNNING", "SUCCESS", "FAILURE", "SKIPPED"};

struct Recorded {
  std::string db;
  std::string run_id;
  std::vector<StoredEvent> status_events;  // as stored, in order
  std::int64_t created_unix_s = 0;
};

RunRecord miniRecord() {
  RunRecord record;
  record.scenario = "mini";
  record.seeds = {1};
  record.operator_mode = "auto";
  record.source = "run";
  return record;
}

// A run of `mini` whose events are what its tree does when every node succeeds on its first
// tick, in the order it ticks them, at 0.1 s a node; a "run" event between them.
Recorded recordRun(const std::string& name, const ReferenceNumbering& reference) {
  Recorded r;
  r.db = (tempDir() / (name + ".db")).string();
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(r.db + suffix);
  ResultsStore store(r.db);
  r.run_id = store.beginRun(miniRecord());
  std::vector<StoredEvent> events;
  std::uint64_t sequence = 0;
  double t = 0.0;
  auto add = [&](const ExpectedNode& node, const char* prev, const char* status) {
    StoredEvent e{++sequence, 1, t, "status",
                  json{{"uid", node.uid},
                       {"path", node.path},
                       {"id", node.tag},
                       {"prev", prev},
                       {"status", status}}
                      .dump()};
    events.push_back(e);
    r.status_events.push_back(e);
  };
  events.push_back({++sequence, 1, 0.0, "run", R"({"status":"running"})"});
  for (const ExpectedNode& node : reference.nodes) add(node, "IDLE", "RUNNING");
  for (auto it = reference.nodes.rbegin(); it != reference.nodes.rend(); ++it) {
    t += 0.1;
    add(*it, "RUNNING", it->uid % 7 == 0 ? "FAILURE" : "SUCCESS");
  }
  for (const ExpectedNode& node : reference.nodes)
    add(node, node.uid % 7 == 0 ? "FAILURE" : "SUCCESS", "IDLE");
  store.appendEvents(r.run_id, events);
  const std::optional<StoredRun> run = store.run(r.run_id);
  std::tm tm{};
  std::istringstream(run->created_at) >> std::get_time(&tm, "%Y-%m-%dT%H:%M:%SZ");
  r.created_unix_s = timegm(&tm);
  return r;
}

std::uint64_t littleEndian(const std::string& bytes, std::size_t at, int n) {
  std::uint64_t value = 0;
  for (int i = n - 1; i >= 0; --i) {
    value = (value << 8) | static_cast<unsigned char>(bytes.at(at + static_cast<std::size_t>(i)));
  }
  return value;
}

// Checks the tree XML of either log: one <BehaviorTree> per subtree instance, every node once
// with BehaviorTree.CPP's uid, SubTrees with their full path, and the node models.
void expectGrootXml(const std::string& xml, const ReferenceNumbering& reference) {
  tinyxml2::XMLDocument doc;
  ASSERT_EQ(doc.Parse(xml.c_str(), xml.size()), tinyxml2::XML_SUCCESS);
  const tinyxml2::XMLElement* root = doc.RootElement();
  ASSERT_STREQ(root->Name(), "root");
  EXPECT_STREQ(root->Attribute("BTCPP_format"), "4");
  std::vector<std::string> instances;
  std::set<int> seen;
  std::function<void(const tinyxml2::XMLElement*)> check = [&](const tinyxml2::XMLElement* el) {
    const int uid = el->IntAttribute("_uid", 0);
    ASSERT_GE(uid, 1) << el->Name();
    ASSERT_LE(uid, static_cast<int>(reference.nodes.size()));
    EXPECT_TRUE(seen.insert(uid).second) << "uid " << uid << " twice";
    const ExpectedNode& expected = reference.nodes[static_cast<std::size_t>(uid) - 1];
    EXPECT_EQ(el->Name(), expected.tag) << "uid " << uid;
    if (expected.tag == "SubTree") {
      EXPECT_EQ(el->Attribute("_fullpath"), expected.path);
      EXPECT_EQ(el->FirstChildElement(), nullptr);
    } else {
      ASSERT_NE(el->Attribute("name"), nullptr);
      EXPECT_TRUE(
          expected.path.ends_with(el->Attribute("name")) ||
          expected.path.ends_with(std::string(el->Attribute("name")) + "::" + std::to_string(uid)))
          << expected.path;
    }
    for (const auto* c = el->FirstChildElement(); c != nullptr; c = c->NextSiblingElement()) {
      check(c);
    }
  };
  for (const auto* bt = root->FirstChildElement("BehaviorTree"); bt != nullptr;
       bt = bt->NextSiblingElement("BehaviorTree")) {
    instances.push_back(bt->Attribute("_fullpath"));
    check(bt->FirstChildElement());
  }
  EXPECT_EQ(instances, reference.instances);
  EXPECT_EQ(seen.size(), reference.nodes.size());
  const tinyxml2::XMLElement* models = root->FirstChildElement("TreeNodesModel");
  ASSERT_NE(models, nullptr);
  std::map<std::string, std::string> kinds;
  for (const auto* m = models->FirstChildElement(); m != nullptr; m = m->NextSiblingElement()) {
    kinds[m->Attribute("ID")] = m->Name();
  }
  EXPECT_EQ(kinds["NavigateTo"], "Action");
  EXPECT_EQ(kinds["IsHoldingPart"], "Condition");
  EXPECT_EQ(kinds["Sequence"], "Control");
  EXPECT_EQ(kinds["RetryUntilSuccessful"], "Decorator");
}

class BtLogExport : public testing::Test {
 protected:
  BtLogExport() : reference(fs::path(kRoot) / "assets/trees/sort_battery.xml") {}
  ReferenceNumbering reference;
};

TEST_F(BtLogExport, BtlogHoldsHeaderTreeWithBtcppUidsAndEveryTransition) {
  ASSERT_GT(reference.nodes.size(), 100u);  // four instances of CollectClass
  const Recorded run = recordRun("btlog", reference);
  const std::string out = (tempDir() / "run.btlog").string();
  const Result result = evbsort("runs export " + run.run_id + " --db " + run.db + " --out " + out +
                                " --format btlog");
  ASSERT_EQ(result.code, 0) << result.err;

  const std::string bytes = readFile(out);
  const std::string magic = "BTCPP4-FileLogger2";
  ASSERT_GT(bytes.size(), magic.size() + 13);
  ASSERT_EQ(bytes.substr(0, magic.size()), magic);
  std::size_t at = magic.size();
  EXPECT_EQ(bytes[at++], '\x01');  // protocol
  const std::size_t xml_size = littleEndian(bytes, at, 4);
  at += 4;
  ASSERT_LE(at + xml_size + 8, bytes.size());
  expectGrootXml(bytes.substr(at, xml_size), reference);
  at += xml_size;
  const std::int64_t start_us = static_cast<std::int64_t>(littleEndian(bytes, at, 8));
  at += 8;
  EXPECT_EQ(start_us, run.created_unix_s * 1000000);

  ASSERT_EQ((bytes.size() - at) % 9, 0u);
  ASSERT_EQ((bytes.size() - at) / 9, run.status_events.size());
  std::uint64_t previous_us = 0;
  for (std::size_t i = 0; at < bytes.size(); ++i, at += 9) {
    const std::uint64_t time_us = littleEndian(bytes, at, 6);
    const std::uint64_t uid = littleEndian(bytes, at + 6, 2);
    const int status = static_cast<unsigned char>(bytes[at + 8]);
    const json payload = json::parse(run.status_events[i].json);
    EXPECT_GE(time_us, previous_us);
    previous_us = time_us;
    EXPECT_EQ(time_us,
              static_cast<std::uint64_t>(std::llround(run.status_events[i].sim_time_s * 1e6)));
    EXPECT_GE(uid, 1u);
    EXPECT_LE(uid, reference.nodes.size());
    EXPECT_EQ(uid, payload["uid"].get<std::uint64_t>());
    ASSERT_LE(status, 4);
    EXPECT_EQ(kStatusNames[static_cast<std::size_t>(status)], payload["status"]);
  }
}

TEST_F(BtLogExport, Db3HoldsSqliteLoggerTablesNodesAndTimedTransitions) {
  const Recorded run = recordRun("db3", reference);
  const std::string out = (tempDir() / "run.db3").string();
  std::ofstream(out) << "an older file to replace";
  const Result result = evbsort("runs export " + run.run_id + " --db " + run.db + " --out " + out);
  ASSERT_EQ(result.code, 0) << result.err;

  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2(out.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  auto rows = [&](const std::string& sql) {
    std::vector<std::vector<std::string>> result_rows;
    sqlite3_stmt* s = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr), SQLITE_OK) << sql;
    while (sqlite3_step(s) == SQLITE_ROW) {
      std::vector<std::string> row;
      for (int c = 0; c < sqlite3_column_count(s); ++c) {
        const unsigned char* text = sqlite3_column_text(s, c);
        row.push_back(text != nullptr ? reinterpret_cast<const char*>(text) : "<null>");
      }
      result_rows.push_back(row);
    }
    sqlite3_finalize(s);
    return result_rows;
  };
  auto columns = [&](const std::string& table) {
    std::string names;
    for (const auto& row : rows("PRAGMA table_info(" + table + ")")) {
      names += row[1] + ":" + row[2] + (row[5] != "0" ? ":pk" : "") + " ";
    }
    return names;
  };
  EXPECT_EQ(columns("Definitions"), "session_id:INTEGER:pk date:TEXT xml_tree:TEXT ");
  EXPECT_EQ(columns("Nodes"), "session_id:INTEGER fullpath:VARCHAR node_uid:INTEGER ");
  EXPECT_EQ(columns("Transitions"),
            "timestamp:INTEGER:pk session_id:INTEGER node_uid:INTEGER duration:INTEGER "
            "state:INTEGER extra_data:VARCHAR ");

  const auto definitions = rows("SELECT session_id, date, xml_tree FROM Definitions");
  ASSERT_EQ(definitions.size(), 1u);
  EXPECT_EQ(definitions[0][0], "1");
  EXPECT_EQ(definitions[0][1].size(), 19u) << definitions[0][1];  // YYYY-MM-DD HH:MM:SS
  expectGrootXml(definitions[0][2], reference);

  const auto nodes = rows("SELECT session_id, fullpath, node_uid FROM Nodes ORDER BY node_uid");
  ASSERT_EQ(nodes.size(), reference.nodes.size());
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    EXPECT_EQ(nodes[i][0], "1");
    EXPECT_EQ(nodes[i][1], reference.nodes[i].path);
    EXPECT_EQ(nodes[i][2], std::to_string(reference.nodes[i].uid));
  }

  const auto transitions = rows(
      "SELECT timestamp, session_id, node_uid, duration, state, extra_data FROM Transitions "
      "ORDER BY timestamp");
  ASSERT_EQ(transitions.size(), run.status_events.size());
  std::int64_t previous = 0;
  std::map<std::string, std::int64_t> started;
  for (std::size_t i = 0; i < transitions.size(); ++i) {
    const json payload = json::parse(run.status_events[i].json);
    const std::int64_t timestamp = std::stoll(transitions[i][0]);
    EXPECT_GT(timestamp, previous);  // strictly: the timestamp is the key
    // Absolute: the run's start plus the sim time, moved on by 1 us where two coincide.
    const std::int64_t expected =
        run.created_unix_s * 1000000 + std::llround(run.status_events[i].sim_time_s * 1e6);
    EXPECT_GE(timestamp, expected);
    EXPECT_LE(timestamp, expected + static_cast<std::int64_t>(transitions.size()));
    previous = timestamp;
    EXPECT_EQ(transitions[i][1], "1");
    EXPECT_EQ(transitions[i][2], std::to_string(payload["uid"].get<int>()));
    const int state = std::stoi(transitions[i][4]);
    ASSERT_LE(state, 4);
    EXPECT_EQ(kStatusNames[static_cast<std::size_t>(state)], payload["status"]);
    EXPECT_EQ(transitions[i][5], "");
    // duration: the time RUNNING, on the transition that ends it; 0 on the others.
    const std::int64_t duration = std::stoll(transitions[i][3]);
    if (payload["status"] == "RUNNING") started[transitions[i][2]] = timestamp;
    if (payload["prev"] == "RUNNING") {
      EXPECT_EQ(duration, timestamp - started.at(transitions[i][2]));
      EXPECT_GT(duration, 0);
    } else {
      EXPECT_EQ(duration, 0);
    }
  }
  sqlite3_close(db);
}

TEST_F(BtLogExport, UnknownRunOrTrialFailsNamingIt) {
  const Recorded run = recordRun("unknown", reference);
  const std::string dir = tempDir().string();
  Result r = evbsort("runs export 999 --db " + run.db + " --out " + dir + "/x.btlog");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("no run '999'"), std::string::npos) << r.err;
  r = evbsort("runs export " + run.run_id + " --db " + run.db + " --trial 2 --out " + dir +
              "/x.btlog");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("trial 2"), std::string::npos) << r.err;
}

TEST_F(BtLogExport, UnwritableOrMisnamedOutputFailsNamingTheFile) {
  const Recorded run = recordRun("unwritable", reference);
  const std::string args = "runs export " + run.run_id + " --db " + run.db;
  Result r = evbsort(args + " --out /nonexistent_dir/x.btlog");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("/nonexistent_dir/x.btlog"), std::string::npos) << r.err;
  r = evbsort(args + " --out /nonexistent_dir/x.db3");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("/nonexistent_dir/x.db3"), std::string::npos) << r.err;
  // Groot2 tells the formats apart by the extension.
  r = evbsort(args + " --format db3 --out " + tempDir().string() + "/x.btlog");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find(".db3 file"), std::string::npos) << r.err;
}

TEST_F(BtLogExport, RunWithoutStatusEventsOrWithAChangedTreeFails) {
  const std::string db = (tempDir() / "quiet.db").string();
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db + suffix);
  ResultsStore store(db);
  const std::string quiet = store.beginRun(miniRecord());
  store.appendEvents(quiet, {{1, 1, 0.0, "run", R"({"status":"running"})"}});
  Result r =
      evbsort("runs export " + quiet + " --db " + db + " --out " + tempDir().string() + "/x.btlog");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("no tree status events"), std::string::npos) << r.err;

  // An event naming a node the tree file no longer has at that uid.
  const std::string changed = store.beginRun(miniRecord());
  store.appendEvents(changed, {{1, 1, 0.0, "status",
                                R"({"uid":2,"path":"renamed","prev":"IDLE","status":"RUNNING"})"}});
  r = evbsort("runs export " + changed + " --db " + db + " --out " + tempDir().string() +
              "/x.btlog");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("changed since the run"), std::string::npos) << r.err;
}

TEST_F(BtLogExport, TreeFileThatNoLongerLoadsFailsNamingIt) {
  const std::string dir = tempDir().string();
  json scenario = json::parse(readFile(fs::path(kRoot) / "assets/scenarios/mini.json"));
  scenario["robot"] = kRoot + "/assets/" + scenario["robot"].get<std::string>();
  scenario["catalog"] = kRoot + "/assets/" + scenario["catalog"].get<std::string>();
  scenario["tree"] = dir + "/broken.xml";
  std::ofstream(dir + "/broken.xml") << R"(<root BTCPP_format="4"><BehaviorTree ID="SortBattery">)"
                                     << R"(<NoSuchNode/></BehaviorTree></root>)";
  std::ofstream(dir + "/broken_scenario.json") << scenario.dump();
  const std::string db = (tempDir() / "broken.db").string();
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db + suffix);
  ResultsStore store(db);
  RunRecord record = miniRecord();
  record.scenario = dir + "/broken_scenario.json";
  const std::string broken = store.beginRun(record);
  store.appendEvents(
      broken, {{1, 1, 0.0, "status", R"({"uid":1,"path":"x","prev":"IDLE","status":"RUNNING"})"}});
  const Result r = evbsort("runs export " + broken + " --db " + db + " --out " + dir + "/x.btlog");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("no longer loads"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("broken.xml"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace evb::server
