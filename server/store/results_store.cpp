// The SQLite results store (see results_store.h): schema, prepared statements and the report
// summary.
#include "server/store/results_store.h"

#include <signal.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <set>

namespace evb::server {
namespace {

using nlohmann::json;

constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS runs (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  scenario TEXT NOT NULL,
  seeds TEXT NOT NULL,
  operator TEXT NOT NULL,
  realtime_factor REAL NOT NULL,
  operator_faults REAL NOT NULL,
  source TEXT NOT NULL,
  status TEXT NOT NULL,
  created_at TEXT NOT NULL,
  finished_at TEXT NOT NULL DEFAULT '',
  sim_time_s REAL NOT NULL DEFAULT 0,
  wall_time_s REAL NOT NULL DEFAULT 0,
  parts_placed INTEGER NOT NULL DEFAULT 0,
  parts_total INTEGER NOT NULL DEFAULT 0,
  failure TEXT NOT NULL DEFAULT '',
  report TEXT NOT NULL DEFAULT '',
  tree TEXT NOT NULL DEFAULT ''
);
CREATE TABLE IF NOT EXISTS trials (
  run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  trial INTEGER NOT NULL,
  seed INTEGER NOT NULL,
  sim_time_s REAL NOT NULL,
  wall_time_s REAL NOT NULL,
  operator_time_s REAL NOT NULL,
  json TEXT NOT NULL,
  PRIMARY KEY (run_id, trial)
);
CREATE TABLE IF NOT EXISTS parts (
  run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  trial INTEGER NOT NULL,
  part_id TEXT NOT NULL,
  class TEXT NOT NULL,
  outcome TEXT NOT NULL,
  attempts INTEGER NOT NULL,
  time_s REAL NOT NULL,
  failure_reason TEXT NOT NULL DEFAULT '',
  failure_attempt INTEGER NOT NULL DEFAULT 0,
  PRIMARY KEY (run_id, trial, part_id)
);
CREATE TABLE IF NOT EXISTS events (
  run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  seq INTEGER NOT NULL,
  trial INTEGER NOT NULL,
  sim_time_s REAL NOT NULL,
  type TEXT NOT NULL,
  json TEXT NOT NULL,
  PRIMARY KEY (run_id, seq)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS run_owners (
  run_id INTEGER PRIMARY KEY REFERENCES runs(id) ON DELETE CASCADE,
  host TEXT NOT NULL,
  pid INTEGER NOT NULL,
  session TEXT NOT NULL
);
)sql";

// The stores open in this process, by session: a run begun through one of them is live while it
// is open (a second store object on the same file, or a restarted server in the same process,
// sees that run's owner gone once the first one closes).
std::mutex live_sessions_mutex;
std::set<std::string>& liveSessions() {
  static std::set<std::string> sessions;
  return sessions;
}

std::string newSession() {
  std::random_device device;
  char text[17];
  std::snprintf(text, sizeof(text), "%08x%08x", device(), device());
  return text;
}

std::string hostName() {
  char name[256] = {};
  if (gethostname(name, sizeof(name) - 1) != 0) return "";
  return name;
}

// Whether the process that began a run still holds it: on this host, the process is alive (and,
// for this process, the store it began the run with is still open). A run of another host cannot
// be checked from here and counts as live.
bool ownerAlive(const std::string& host, std::int64_t pid, const std::string& session) {
  if (host != hostName()) return true;
  if (pid == static_cast<std::int64_t>(getpid())) {
    std::lock_guard lock(live_sessions_mutex);
    return liveSessions().contains(session);
  }
  if (pid <= 0) return false;
  return kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

std::string nowIso() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

// Parses a run id; ids are positive integers written in decimal, anything else matches no run.
std::optional<std::int64_t> parseId(const std::string& run_id) {
  if (run_id.empty() || run_id.size() > 18) return std::nullopt;
  std::int64_t value = 0;
  for (char c : run_id) {
    if (c < '0' || c > '9') return std::nullopt;
    value = value * 10 + (c - '0');
  }
  if (value <= 0) return std::nullopt;
  return value;
}

}  // namespace

struct ResultsStore::Impl {
  std::string path;
  sqlite3* db = nullptr;
  mutable std::mutex mutex;
  int schema_version = kStoreSchemaVersion;
  bool scratch = false;  // StoreAccess::kScratch: journal in memory
  std::string session;   // this store object's, for the runs it begins (run_owners)
  // The columns read for a run and a part: a read-only store of an older version lacks some,
  // which then read as empty.
  std::string run_columns;
  std::string part_columns;

  [[noreturn]] void fail(const std::string& what) const {
    throw StoreError("results store " + path + ": " + what + ": " +
                     (db != nullptr ? sqlite3_errmsg(db) : "no connection"));
  }

  void exec(const char* sql) {
    char* message = nullptr;
    if (sqlite3_exec(db, sql, nullptr, nullptr, &message) != SQLITE_OK) {
      std::string text = message != nullptr ? message : "?";
      sqlite3_free(message);
      throw StoreError("results store " + path + ": " + text);
    }
  }

  // A prepared statement that finalizes itself.
  struct Statement {
    const Impl* impl;
    sqlite3_stmt* stmt = nullptr;
    Statement(const Impl* owner, const char* sql) : impl(owner) {
      if (sqlite3_prepare_v2(impl->db, sql, -1, &stmt, nullptr) != SQLITE_OK) {
        impl->fail(std::string("cannot prepare '") + sql + "'");
      }
    }
    ~Statement() { sqlite3_finalize(stmt); }
    Statement(const Statement&) = delete;
    Statement& operator=(const Statement&) = delete;
    Statement& bind(int index, std::int64_t value) {
      sqlite3_bind_int64(stmt, index, value);
      return *this;
    }
    Statement& bind(int index, double value) {
      sqlite3_bind_double(stmt, index, value);
      return *this;
    }
    Statement& bind(int index, const std::string& value) {
      sqlite3_bind_text(stmt, index, value.data(), static_cast<int>(value.size()),
                        SQLITE_TRANSIENT);
      return *this;
    }
    bool step() {
      const int rc = sqlite3_step(stmt);
      if (rc == SQLITE_ROW) return true;
      if (rc == SQLITE_DONE) return false;
      impl->fail("statement failed");
    }
    void run() {
      step();
      sqlite3_reset(stmt);
      sqlite3_clear_bindings(stmt);
    }
    std::int64_t integer(int column) const { return sqlite3_column_int64(stmt, column); }
    double real(int column) const { return sqlite3_column_double(stmt, column); }
    std::string text(int column) const {
      const unsigned char* value = sqlite3_column_text(stmt, column);
      return value != nullptr ? reinterpret_cast<const char*>(value) : "";
    }
  };

  // Commits on scope exit unless an exception unwinds (then rolls back).
  struct Transaction {
    Impl* impl;
    bool done = false;
    explicit Transaction(Impl* owner) : impl(owner) { impl->exec("BEGIN IMMEDIATE"); }
    void commit() {
      impl->exec("COMMIT");
      done = true;
    }
    ~Transaction() {
      if (!done) sqlite3_exec(impl->db, "ROLLBACK", nullptr, nullptr, nullptr);
    }
  };

  bool hasColumn(const char* table, const char* column) {
    Statement s(this, (std::string("PRAGMA table_info(") + table + ")").c_str());
    while (s.step()) {
      if (s.text(1) == column) return true;
    }
    return false;
  }

  int userVersion() {
    Statement s(this, "PRAGMA user_version");
    return s.step() ? static_cast<int>(s.integer(0)) : 0;
  }

  void chooseColumns() {
    const bool has_tree = hasColumn("runs", "tree");
    const bool has_reasons = hasColumn("parts", "failure_reason");
    run_columns =
        "id, scenario, seeds, operator, realtime_factor, operator_faults, source, status, "
        "created_at, finished_at, sim_time_s, wall_time_s, parts_placed, parts_total, failure, "
        "(SELECT COUNT(*) FROM trials t WHERE t.run_id = runs.id), "
        // Totals over every part recorded: the ended trials and the one going on or interrupted,
        // the same parts the report rebuilt by runReport counts.
        "(SELECT COUNT(*) FROM parts p WHERE p.run_id = runs.id AND p.outcome = 'placed'), "
        "(SELECT COUNT(*) FROM parts p WHERE p.run_id = runs.id), "
        "(SELECT AVG(t.sim_time_s) FROM trials t WHERE t.run_id = runs.id), ";
    run_columns += has_tree ? "tree" : "''";
    part_columns = "trial, part_id, class, outcome, attempts, time_s, ";
    part_columns += has_reasons ? "failure_reason, failure_attempt" : "'', 0";
  }

  static StoredRun readRun(const Statement& s) {
    StoredRun run;
    run.id = std::to_string(s.integer(0));
    run.record.scenario = s.text(1);
    for (const json& seed : json::parse(s.text(2), nullptr, false)) {
      if (seed.is_number_unsigned()) run.record.seeds.push_back(seed.get<std::uint64_t>());
    }
    run.record.operator_mode = s.text(3);
    run.record.realtime_factor = s.real(4);
    run.record.operator_fault_probability = s.real(5);
    run.record.source = s.text(6);
    run.status = s.text(7);
    run.created_at = s.text(8);
    run.finished_at = s.text(9);
    run.sim_time_s = s.real(10);
    run.wall_time_s = s.real(11);
    run.parts_placed = static_cast<int>(s.integer(12));
    run.parts_total = static_cast<int>(s.integer(13));
    run.failure = s.text(14);
    run.trials = static_cast<int>(s.integer(15));
    run.trials_placed = static_cast<int>(s.integer(16));
    run.trials_total = static_cast<int>(s.integer(17));
    run.trials_sim_time_s_mean = s.real(18);
    run.record.tree = s.text(19);
    return run;
  }

  void insertPart(std::int64_t id, const StoredPart& part) {
    Statement s(this,
                "INSERT OR REPLACE INTO parts (run_id, trial, part_id, class, outcome, attempts, "
                "time_s, failure_reason, failure_attempt) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)");
    s.bind(1, id).bind(2, std::int64_t{part.trial}).bind(3, part.part_id).bind(4, part.part_class);
    s.bind(5, part.outcome).bind(6, std::int64_t{part.attempts}).bind(7, part.time_s);
    s.bind(8, part.failure_reason).bind(9, std::int64_t{part.failure_attempt});
    s.run();
  }

  // Stores written before parts carried their failure reason gain the columns (empty, 0).
  void addMissingPartColumns() {
    bool has_reason = false, has_attempt = false;
    {
      Statement s(this, "PRAGMA table_info(parts)");
      while (s.step()) {
        has_reason = has_reason || s.text(1) == "failure_reason";
        has_attempt = has_attempt || s.text(1) == "failure_attempt";
      }
    }
    if (!has_reason) exec("ALTER TABLE parts ADD COLUMN failure_reason TEXT NOT NULL DEFAULT ''");
    if (!has_attempt) {
      exec("ALTER TABLE parts ADD COLUMN failure_attempt INTEGER NOT NULL DEFAULT 0");
    }
  }

  // Runs recorded as going on whose process is gone (killed, crashed) are interrupted; those of
  // a process still running (another `evbsort run`, a server) keep their status. Runs of builds
  // that recorded no owner count as gone.
  void markInterrupted() {
    std::vector<std::int64_t> gone;
    {
      Statement s(this,
                  "SELECT r.id, o.host, o.pid, o.session FROM runs r LEFT JOIN run_owners o ON "
                  "o.run_id = r.id WHERE r.status IN ('created', 'running', 'paused')");
      while (s.step()) {
        const bool owned = sqlite3_column_type(s.stmt, 1) != SQLITE_NULL;
        if (!owned || !ownerAlive(s.text(1), s.integer(2), s.text(3))) gone.push_back(s.integer(0));
      }
    }
    for (const std::int64_t id : gone) {
      Statement update(this, "UPDATE runs SET status = 'interrupted' WHERE id = ?");
      update.bind(1, id);
      update.run();
      Statement forget(this, "DELETE FROM run_owners WHERE run_id = ?");
      forget.bind(1, id);
      forget.run();
    }
  }

  // Brings a store of an older build to this build's tables (its rows stay as they are).
  void upgradeSchema() {
    addMissingPartColumns();
    if (!hasColumn("runs", "tree"))
      exec("ALTER TABLE runs ADD COLUMN tree TEXT NOT NULL DEFAULT ''");
    exec(("PRAGMA user_version = " + std::to_string(kStoreSchemaVersion)).c_str());
  }
};

ResultsStore::ResultsStore(const std::string& path, StoreAccess access)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  const int flags = access == StoreAccess::kReadOnly
                        ? SQLITE_OPEN_READONLY | SQLITE_OPEN_FULLMUTEX
                        : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX |
                              SQLITE_OPEN_URI;  // copyTrials attaches its source read-only
  if (sqlite3_open_v2(path.c_str(), &impl_->db, flags, nullptr) != SQLITE_OK) {
    std::string message = impl_->db != nullptr ? sqlite3_errmsg(impl_->db) : "out of memory";
    sqlite3_close(impl_->db);
    impl_->db = nullptr;
    throw StoreError("results store " + path + ": cannot open: " + message);
  }
  sqlite3_busy_timeout(impl_->db, 5000);
  if (access == StoreAccess::kReadOnly) {
    try {
      // Fails here, not at the first query, when the file is no results store (or none at all).
      impl_->exec("SELECT id FROM runs LIMIT 1");
      impl_->exec("SELECT trial FROM trials LIMIT 1");
      const int version = impl_->userVersion();
      impl_->schema_version = version > 0 ? version : 1;
      impl_->chooseColumns();
    } catch (...) {
      sqlite3_close(impl_->db);
      impl_->db = nullptr;
      throw;
    }
    return;
  }
  try {
    if (access == StoreAccess::kScratch) {
      impl_->scratch = true;
      // The journal in memory still rolls a failed statement back.
      impl_->exec("PRAGMA journal_mode=MEMORY");
      impl_->exec("PRAGMA synchronous=OFF");
      // A merge fills the new file with millions of events: with 16 KiB pages instead of 4 KiB
      // its B-trees have a quarter of the pages to split and write (the copy of 1,000 trials'
      // events takes 0.87 s instead of 1.28 s). Only takes effect before the first table exists.
      impl_->exec("PRAGMA page_size=16384");
    } else {
      // WAL lets readers (another `evbsort runs list`) proceed while a run writes; NORMAL sync
      // keeps every committed transaction across a killed process (only an OS crash may lose the
      // last).
      impl_->exec("PRAGMA journal_mode=WAL");
      impl_->exec("PRAGMA synchronous=NORMAL");
    }
    impl_->exec("PRAGMA foreign_keys=ON");
    const int version = impl_->userVersion();
    if (version > kStoreSchemaVersion) {
      throw StoreError("results store " + path + " has schema version " + std::to_string(version) +
                       ", newer than this build's " + std::to_string(kStoreSchemaVersion) +
                       ": use the evbsort that wrote it, or a newer one");
    }
    impl_->exec(kSchema);
    impl_->upgradeSchema();
    impl_->chooseColumns();
    impl_->session = newSession();
    {
      std::lock_guard lock(live_sessions_mutex);
      liveSessions().insert(impl_->session);
    }
    impl_->markInterrupted();
  } catch (...) {
    sqlite3_close(impl_->db);
    impl_->db = nullptr;
    throw;
  }
}

ResultsStore::~ResultsStore() {
  if (impl_ && !impl_->session.empty()) {
    std::lock_guard lock(live_sessions_mutex);
    liveSessions().erase(impl_->session);
  }
  if (impl_ && impl_->db != nullptr) sqlite3_close(impl_->db);
}

const std::string& ResultsStore::path() const { return impl_->path; }

int ResultsStore::schemaVersion() const { return impl_->schema_version; }

std::string ResultsStore::beginRun(const RunRecord& record) {
  std::lock_guard lock(impl_->mutex);
  Impl::Statement s(
      impl_.get(),
      "INSERT INTO runs (scenario, seeds, operator, realtime_factor, operator_faults, "
      "source, status, created_at, tree) VALUES (?, ?, ?, ?, ?, ?, 'created', ?, ?)");
  s.bind(1, record.scenario).bind(2, json(record.seeds).dump()).bind(3, record.operator_mode);
  s.bind(4, record.realtime_factor).bind(5, record.operator_fault_probability);
  s.bind(6, record.source).bind(7, nowIso()).bind(8, record.tree);
  s.run();
  const std::int64_t id = sqlite3_last_insert_rowid(impl_->db);
  // Who runs it: another process opening the store leaves it alone while this one lives.
  Impl::Statement owner(impl_.get(),
                        "INSERT OR REPLACE INTO run_owners (run_id, host, pid, session) VALUES "
                        "(?, ?, ?, ?)");
  owner.bind(1, id).bind(2, hostName()).bind(3, static_cast<std::int64_t>(getpid()));
  owner.bind(4, impl_->session);
  owner.run();
  return std::to_string(id);
}

void ResultsStore::updateProgress(const std::string& run_id, const std::string& status,
                                  double sim_time_s, double wall_time_s, int parts_placed,
                                  int parts_total) {
  const auto id = parseId(run_id);
  if (!id) return;
  std::lock_guard lock(impl_->mutex);
  Impl::Statement s(
      impl_.get(),
      "UPDATE runs SET status = ?, sim_time_s = ?, wall_time_s = ?, parts_placed = ?, "
      "parts_total = ? WHERE id = ?");
  s.bind(1, status).bind(2, sim_time_s).bind(3, wall_time_s);
  s.bind(4, std::int64_t{parts_placed}).bind(5, std::int64_t{parts_total}).bind(6, *id);
  s.run();
}

void ResultsStore::appendEvents(const std::string& run_id, const std::vector<StoredEvent>& events) {
  const auto id = parseId(run_id);
  if (!id || events.empty()) return;
  std::lock_guard lock(impl_->mutex);
  Impl::Transaction transaction(impl_.get());
  Impl::Statement s(impl_.get(),
                    "INSERT OR IGNORE INTO events (run_id, seq, trial, sim_time_s, type, json) "
                    "VALUES (?, ?, ?, ?, ?, ?)");
  for (const StoredEvent& event : events) {
    s.bind(1, *id).bind(2, static_cast<std::int64_t>(event.sequence));
    s.bind(3, std::int64_t{event.trial}).bind(4, event.sim_time_s).bind(5, event.type);
    s.bind(6, event.json);
    s.run();
  }
  transaction.commit();
}

void ResultsStore::recordPart(const std::string& run_id, const StoredPart& part) {
  const auto id = parseId(run_id);
  if (!id) return;
  std::lock_guard lock(impl_->mutex);
  impl_->insertPart(*id, part);
}

void ResultsStore::recordTrial(const std::string& run_id, int trial,
                               const std::string& trial_json) {
  const auto id = parseId(run_id);
  if (!id) return;
  const json doc = json::parse(trial_json, nullptr, false);
  if (!doc.is_object()) throw StoreError("results store " + path() + ": trial JSON is no object");
  std::lock_guard lock(impl_->mutex);
  Impl::Transaction transaction(impl_.get());
  {
    Impl::Statement s(impl_.get(),
                      "INSERT OR REPLACE INTO trials (run_id, trial, seed, sim_time_s, "
                      "wall_time_s, operator_time_s, json) VALUES (?, ?, ?, ?, ?, ?, ?)");
    s.bind(1, *id).bind(2, std::int64_t{trial});
    s.bind(3, doc.value("seed", std::int64_t{0})).bind(4, doc.value("sim_time_s", 0.0));
    s.bind(5, doc.value("wall_time_s", 0.0)).bind(6, doc.value("operator_time_s", 0.0));
    s.bind(7, trial_json);
    s.run();
  }
  if (doc.contains("parts") && doc["parts"].is_array()) {
    for (const json& p : doc["parts"]) {
      if (!p.is_object()) continue;
      StoredPart part;
      part.trial = trial;
      part.part_id = p.value("id", "");
      part.part_class = p.value("class", "");
      part.outcome = p.value("outcome", "");
      part.attempts = p.value("attempts", 0);
      part.time_s = p.value("time_s", 0.0);
      part.failure_reason = p.value("failure_reason", "");
      part.failure_attempt = p.value("failure_attempt", 0);
      impl_->insertPart(*id, part);
    }
  }
  transaction.commit();
}

void ResultsStore::finishRun(const std::string& run_id, const std::string& status,
                             const std::string& report_json, const std::string& failure) {
  const auto id = parseId(run_id);
  if (!id) return;
  std::lock_guard lock(impl_->mutex);
  Impl::Statement s(impl_.get(),
                    "UPDATE runs SET status = ?, report = ?, failure = ?, finished_at = ? WHERE id "
                    "= ?");
  s.bind(1, status).bind(2, report_json).bind(3, failure).bind(4, nowIso()).bind(5, *id);
  s.run();
  Impl::Statement forget(impl_.get(), "DELETE FROM run_owners WHERE run_id = ?");
  forget.bind(1, *id);
  forget.run();
}

void ResultsStore::copyTrials(const ResultsStore& source, const std::string& source_run_id,
                              const std::string& run_id,
                              const std::vector<std::pair<int, int>>& numbers) {
  const auto from = parseId(source_run_id);
  const auto to = parseId(run_id);
  if (!from || !to || numbers.empty()) return;
  const std::string& source_path = source.path();
  if (source_path.empty() || source_path == ":memory:") {
    throw StoreError("results store " + path() + ": cannot copy trials from an in-memory store");
  }
  // A URI, so that the source is attached read-only; its path's URI characters are escaped.
  std::string uri = "file:";
  for (char c : source_path) {
    if (c == '%' || c == '?' || c == '#') {
      char escaped[4];
      std::snprintf(escaped, sizeof(escaped), "%%%02X", static_cast<unsigned char>(c));
      uri += escaped;
    } else {
      uri += c;
    }
  }
  uri += "?mode=ro";
  std::lock_guard lock(impl_->mutex);
  {
    Impl::Statement attach(impl_.get(), "ATTACH DATABASE ? AS merge_source");
    attach.bind(1, uri);
    attach.run();
  }
  try {
    bool has_reasons = false;
    {
      Impl::Statement s(impl_.get(), "PRAGMA merge_source.table_info(parts)");
      while (s.step()) has_reasons = has_reasons || s.text(1) == "failure_reason";
    }
    impl_->exec(
        "CREATE TEMP TABLE IF NOT EXISTS merge_numbers (source INTEGER PRIMARY KEY, "
        "target INTEGER NOT NULL)");
    Impl::Transaction transaction(impl_.get());
    impl_->exec("DELETE FROM temp.merge_numbers");
    {
      Impl::Statement s(impl_.get(), "INSERT INTO temp.merge_numbers VALUES (?, ?)");
      for (const auto& [source_trial, trial] : numbers) {
        s.bind(1, std::int64_t{source_trial}).bind(2, std::int64_t{trial});
        s.run();
      }
    }
    const char* copies[] = {
        "INSERT OR REPLACE INTO trials (run_id, trial, seed, sim_time_s, wall_time_s, "
        "operator_time_s, json) SELECT ?1, m.target, t.seed, t.sim_time_s, t.wall_time_s, "
        "t.operator_time_s, t.json FROM merge_source.trials t JOIN temp.merge_numbers m ON "
        "m.source = t.trial WHERE t.run_id = ?2",
        has_reasons
            ? "INSERT OR REPLACE INTO parts (run_id, trial, part_id, class, outcome, attempts, "
              "time_s, failure_reason, failure_attempt) SELECT ?1, m.target, p.part_id, p.class, "
              "p.outcome, p.attempts, p.time_s, p.failure_reason, p.failure_attempt FROM "
              "merge_source.parts p JOIN temp.merge_numbers m ON m.source = p.trial WHERE "
              "p.run_id = ?2 ORDER BY p.trial, p.rowid"
            : "INSERT OR REPLACE INTO parts (run_id, trial, part_id, class, outcome, attempts, "
              "time_s) SELECT ?1, m.target, p.part_id, p.class, p.outcome, p.attempts, p.time_s "
              "FROM merge_source.parts p JOIN temp.merge_numbers m ON m.source = p.trial WHERE "
              "p.run_id = ?2 ORDER BY p.trial, p.rowid",
        "INSERT OR IGNORE INTO events (run_id, seq, trial, sim_time_s, type, json) SELECT ?1, "
        "e.seq, m.target, e.sim_time_s, e.type, e.json FROM merge_source.events e JOIN "
        "temp.merge_numbers m ON m.source = e.trial WHERE e.run_id = ?2",
    };
    for (const char* sql : copies) {
      Impl::Statement s(impl_.get(), sql);
      s.bind(1, *to).bind(2, *from);
      s.run();
    }
    transaction.commit();
  } catch (...) {
    sqlite3_exec(impl_->db, "DETACH DATABASE merge_source", nullptr, nullptr, nullptr);
    throw;
  }
  impl_->exec("DETACH DATABASE merge_source");
}

void ResultsStore::deleteRun(const std::string& run_id) {
  const auto id = parseId(run_id);
  if (!id) return;
  std::lock_guard lock(impl_->mutex);
  Impl::Statement s(impl_.get(), "DELETE FROM runs WHERE id = ?");
  s.bind(1, *id);
  s.run();
}

namespace {

// The tables and indexes of a connection's main database, one line each, in name order.
std::string tablesOf(sqlite3* db) {
  std::string out;
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(
          db,
          "SELECT type || ' ' || name || ' ' || coalesce(sql, '') FROM sqlite_master "
          "WHERE name != 'sqlite_sequence' ORDER BY name",
          -1, &s, nullptr) != SQLITE_OK) {
    return "";
  }
  while (sqlite3_step(s) == SQLITE_ROW) {
    const unsigned char* line = sqlite3_column_text(s, 0);
    out += (line != nullptr ? reinterpret_cast<const char*>(line) : "");
    out += '\n';
  }
  sqlite3_finalize(s);
  return out;
}

}  // namespace

bool ResultsStore::hasCurrentTables() const {
  static const std::string current = [] {
    const ResultsStore fresh(":memory:");
    return tablesOf(fresh.impl_->db);
  }();
  std::lock_guard lock(impl_->mutex);
  return impl_->schema_version == kStoreSchemaVersion && tablesOf(impl_->db) == current;
}

void ResultsStore::replaceWithCopyOf(const ResultsStore& source) {
  std::scoped_lock lock(impl_->mutex, source.impl_->mutex);
  sqlite3_backup* backup = sqlite3_backup_init(impl_->db, "main", source.impl_->db, "main");
  if (backup == nullptr) impl_->fail("cannot copy " + source.path());
  const int rc = sqlite3_backup_step(backup, -1);  // every page in one step: one snapshot
  sqlite3_backup_finish(backup);
  if (rc != SQLITE_DONE) impl_->fail("cannot copy " + source.path());
  // The copied header carries the source's journal mode (WAL); this file keeps its own, so that
  // it stays one file until it is renamed into place.
  impl_->exec(impl_->scratch ? "PRAGMA journal_mode=MEMORY" : "PRAGMA journal_mode=WAL");
  impl_->schema_version = source.impl_->schema_version;
  impl_->chooseColumns();
}

void ResultsStore::restartRun(const std::string& run_id, const RunRecord& record) {
  const auto id = parseId(run_id);
  if (!id) return;
  std::lock_guard lock(impl_->mutex);
  Impl::Statement s(
      impl_.get(),
      "UPDATE runs SET scenario = ?, seeds = ?, operator = ?, realtime_factor = ?, "
      "operator_faults = ?, source = ?, status = 'created', created_at = ?, tree = ?, "
      "finished_at = '', sim_time_s = 0, wall_time_s = 0, parts_placed = 0, parts_total = 0, "
      "failure = '', report = '' WHERE id = ?");
  s.bind(1, record.scenario).bind(2, json(record.seeds).dump()).bind(3, record.operator_mode);
  s.bind(4, record.realtime_factor).bind(5, record.operator_fault_probability);
  s.bind(6, record.source).bind(7, nowIso()).bind(8, record.tree).bind(9, *id);
  s.run();
}

void ResultsStore::keepOnly(const std::vector<int>& trials) {
  std::lock_guard lock(impl_->mutex);
  Impl::Transaction transaction(impl_.get());
  const auto kept = static_cast<std::int64_t>(trials.size());
  {
    Impl::Statement s(impl_.get(), "DELETE FROM runs WHERE id > ? OR id < 1");
    s.bind(1, kept);
    s.run();
  }
  for (const char* table : {"trials", "parts", "events"}) {
    // The runs deleted above took theirs along (ON DELETE CASCADE); rows of no run at all go too.
    {
      Impl::Statement s(
          impl_.get(),
          (std::string("DELETE FROM ") + table + " WHERE run_id > ? OR run_id < 1").c_str());
      s.bind(1, kept);
      s.run();
    }
    Impl::Statement s(impl_.get(), (std::string("DELETE FROM ") + table +
                                    " WHERE run_id = ? AND (trial < 1 OR trial > ?)")
                                       .c_str());
    for (std::int64_t run = 1; run <= kept; ++run) {
      s.bind(1, run).bind(2, std::int64_t{trials[static_cast<std::size_t>(run - 1)]});
      s.run();
    }
  }
  {
    Impl::Statement s(impl_.get(), "UPDATE sqlite_sequence SET seq = ? WHERE name = 'runs'");
    s.bind(1, kept);
    s.run();
  }
  transaction.commit();
}

std::vector<StoredRun> ResultsStore::listRuns(int limit) const {
  std::lock_guard lock(impl_->mutex);
  Impl::Statement s(
      impl_.get(),
      ("SELECT " + impl_->run_columns + " FROM runs ORDER BY id DESC LIMIT ?").c_str());
  s.bind(1, std::int64_t{limit});
  std::vector<StoredRun> runs;
  while (s.step()) runs.push_back(Impl::readRun(s));
  return runs;
}

std::optional<StoredRun> ResultsStore::run(const std::string& run_id) const {
  const auto id = parseId(run_id);
  if (!id) return std::nullopt;
  std::lock_guard lock(impl_->mutex);
  Impl::Statement s(impl_.get(),
                    ("SELECT " + impl_->run_columns + " FROM runs WHERE id = ?").c_str());
  s.bind(1, *id);
  if (!s.step()) return std::nullopt;
  return Impl::readRun(s);
}

std::vector<StoredPart> ResultsStore::parts(const std::string& run_id) const {
  std::vector<StoredPart> parts;
  const auto id = parseId(run_id);
  if (!id) return parts;
  std::lock_guard lock(impl_->mutex);
  Impl::Statement s(impl_.get(), ("SELECT " + impl_->part_columns +
                                  " FROM parts WHERE run_id = ? ORDER BY trial, rowid")
                                     .c_str());
  s.bind(1, *id);
  while (s.step()) {
    StoredPart part;
    part.trial = static_cast<int>(s.integer(0));
    part.part_id = s.text(1);
    part.part_class = s.text(2);
    part.outcome = s.text(3);
    part.attempts = static_cast<int>(s.integer(4));
    part.time_s = s.real(5);
    part.failure_reason = s.text(6);
    part.failure_attempt = static_cast<int>(s.integer(7));
    parts.push_back(std::move(part));
  }
  return parts;
}

std::optional<std::string> ResultsStore::runReport(const std::string& run_id) const {
  const std::optional<StoredRun> info = run(run_id);
  if (!info) return std::nullopt;
  const std::int64_t id = *parseId(run_id);
  json report;
  std::map<int, json> trials;
  {
    std::lock_guard lock(impl_->mutex);
    Impl::Statement s(impl_.get(), "SELECT report FROM runs WHERE id = ?");
    s.bind(1, id);
    if (s.step() && !s.text(0).empty()) return s.text(0);
    Impl::Statement t(impl_.get(),
                      "SELECT trial, json FROM trials WHERE run_id = ? ORDER BY trial");
    t.bind(1, id);
    while (t.step())
      trials[static_cast<int>(t.integer(0))] = json::parse(t.text(1), nullptr, false);
  }
  // No final report (the run goes on, or its process died): rebuild one from what was recorded.
  report["scenario"] = info->record.scenario;
  report["seeds"] = info->record.seeds;
  report["trials"] = json::array();
  std::map<int, std::vector<StoredPart>> parts_by_trial;
  for (StoredPart& part : parts(run_id)) parts_by_trial[part.trial].push_back(std::move(part));
  for (const auto& [trial, parts] : parts_by_trial) {
    if (!trials.contains(trial)) {
      json entry;
      // Trials are numbered from 1; stores of older versions numbered a server run's trial 0.
      const std::size_t seed_index = trial > 0 ? static_cast<std::size_t>(trial - 1) : 0;
      entry["seed"] = seed_index < info->record.seeds.size() ? info->record.seeds[seed_index] : 0;
      entry["sim_time_s"] = info->sim_time_s;
      entry["wall_time_s"] = info->wall_time_s;
      entry["operator_time_s"] = 0.0;
      entry["partial"] = true;
      json classes = json::object();
      json list = json::array();
      for (const StoredPart& part : parts) {
        json& c = classes[part.part_class];
        if (!c.is_object()) c = {{"placed", 0}, {"total", 0}, {"time_s", 0.0}};
        c["placed"] = c.value("placed", 0) + (part.outcome == "placed" ? 1 : 0);
        c["total"] = c.value("total", 0) + 1;
        c["time_s"] = c.value("time_s", 0.0) + part.time_s;
        list.push_back({{"id", part.part_id},
                        {"class", part.part_class},
                        {"outcome", part.outcome},
                        {"attempts", part.attempts},
                        {"failure_reason", part.failure_reason},
                        {"failure_attempt", part.failure_attempt},
                        {"time_s", part.time_s}});
      }
      entry["classes"] = classes;
      entry["parts"] = list;
      trials[trial] = entry;
    }
  }
  for (auto& [trial, entry] : trials) report["trials"].push_back(entry);
  return summarizeReport(report.dump());
}

std::vector<StoredEvent> ResultsStore::events(const std::string& run_id,
                                              std::uint64_t after_sequence, int limit) const {
  std::vector<StoredEvent> events;
  const auto id = parseId(run_id);
  if (!id) return events;
  std::lock_guard lock(impl_->mutex);
  Impl::Statement s(
      impl_.get(),
      "SELECT seq, trial, sim_time_s, type, json FROM events WHERE run_id = ? AND seq "
      "> ? ORDER BY seq LIMIT ?");
  s.bind(1, *id).bind(2, static_cast<std::int64_t>(after_sequence)).bind(3, std::int64_t{limit});
  while (s.step()) {
    events.push_back(StoredEvent{static_cast<std::uint64_t>(s.integer(0)),
                                 static_cast<int>(s.integer(1)), s.real(2), s.text(3), s.text(4)});
  }
  return events;
}

std::vector<StoredTrial> ResultsStore::trials(const std::string& run_id) const {
  std::vector<StoredTrial> trials;
  const auto id = parseId(run_id);
  if (!id) return trials;
  std::lock_guard lock(impl_->mutex);
  Impl::Statement s(impl_.get(),
                    "SELECT trial, json, seed FROM trials WHERE run_id = ? ORDER BY trial");
  s.bind(1, *id);
  while (s.step()) {
    trials.push_back(
        {static_cast<int>(s.integer(0)), s.text(1), static_cast<std::uint64_t>(s.integer(2))});
  }
  return trials;
}

std::int64_t ResultsStore::eventCount(const std::string& run_id) const {
  const auto id = parseId(run_id);
  if (!id) return 0;
  std::lock_guard lock(impl_->mutex);
  Impl::Statement s(impl_.get(), "SELECT COUNT(*) FROM events WHERE run_id = ?");
  s.bind(1, *id);
  return s.step() ? s.integer(0) : 0;
}

std::string summarizeReport(const std::string& report_json) {
  json report = json::parse(report_json);
  int placed = 0;
  int total = 0;
  double sim_time_sum = 0.0;
  int trial_count = 0;
  struct ClassFigures {
    int placed = 0;
    int total = 0;
    std::vector<double> times;
  };
  std::map<std::string, ClassFigures> classes;
  const json trials = report.value("trials", json::array());
  // A trial cut short (rebuilt by the store) counts its parts, but its times would pull the means
  // down: they are left out, unless no trial ended.
  const bool any_ended = std::any_of(trials.begin(), trials.end(), [](const json& trial) {
    return !trial.value("partial", false);
  });
  for (const json& trial : trials) {
    const bool timed = !any_ended || !trial.value("partial", false);
    if (timed) {
      ++trial_count;
      sim_time_sum += trial.value("sim_time_s", 0.0);
    }
    // Bound to a local: items() of a temporary would dangle inside the loop.
    const json trial_classes = trial.value("classes", json::object());
    for (const auto& [name, figures] : trial_classes.items()) {
      ClassFigures& c = classes[name];
      c.placed += figures.value("placed", 0);
      c.total += figures.value("total", 0);
      if (timed) c.times.push_back(figures.value("time_s", 0.0));
      placed += figures.value("placed", 0);
      total += figures.value("total", 0);
    }
  }
  json summary;
  summary["placed"] = placed;
  summary["total"] = total;
  summary["success_rate"] = total > 0 ? static_cast<double>(placed) / total : 0.0;
  summary["sim_time_s_mean"] = trial_count > 0 ? sim_time_sum / trial_count : 0.0;
  summary["classes"] = json::object();
  for (const auto& [name, c] : classes) {
    double mean = 0.0;
    for (double t : c.times) mean += t;
    mean = c.times.empty() ? 0.0 : mean / static_cast<double>(c.times.size());
    double variance = 0.0;
    for (double t : c.times) variance += (t - mean) * (t - mean);
    // Sample standard deviation over trials (n - 1), as a table of repeated trials reports it.
    const double std_s =
        c.times.size() > 1 ? std::sqrt(variance / static_cast<double>(c.times.size() - 1)) : 0.0;
    summary["classes"][name] = {
        {"placed", c.placed}, {"total", c.total}, {"time_s_mean", mean}, {"time_s_std", std_s}};
  }
  report["summary"] = summary;
  return report.dump();
}

}  // namespace evb::server
