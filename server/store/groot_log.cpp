// Writers of BehaviorTree.CPP's FileLogger2 (.btlog) and SqliteLogger (.db3) formats. The layouts
// follow bt_file_logger_v2.cpp and bt_sqlite_logger.cpp of BehaviorTree.CPP 4.x, so that Groot2
// replays a run recorded by our engine as if BehaviorTree.CPP had logged it.
#include "server/store/groot_log.h"

#include <sqlite3.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include "server/store/results_store.h"

namespace evb::server {
namespace {

constexpr std::uint8_t kIdle = 0;
constexpr std::uint8_t kRunning = 1;

// Groot2 reads the integers little-endian whatever the host (BehaviorTree.CPP writes the header
// with flatbuffers' little-endian WriteScalar and the transitions as x86 memory).
void putLittleEndian(std::string& out, std::uint64_t value, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((value >> (8 * i)) & 0xff));
}

// An output file is replaced; anything else at its path (a directory, a device) is left alone.
void removeOldOutput(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::symlink_status(path, ec);
  if (ec || !std::filesystem::exists(status)) return;
  if (!std::filesystem::is_regular_file(status)) {
    throw StoreError("cannot write " + path + ": it exists and is not a regular file");
  }
  if (!std::filesystem::remove(path, ec) || ec) {
    throw StoreError("cannot replace " + path + ": " + ec.message());
  }
}

class Database {
 public:
  explicit Database(const std::string& path) : path_(path) {
    if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) !=
        SQLITE_OK) {
      const std::string why = db_ != nullptr ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      throw StoreError("cannot write " + path + ": " + why);
    }
  }
  ~Database() { sqlite3_close(db_); }
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  void exec(const char* sql) {
    char* message = nullptr;
    if (sqlite3_exec(db_, sql, nullptr, nullptr, &message) != SQLITE_OK) {
      const std::string why = message != nullptr ? message : sqlite3_errmsg(db_);
      sqlite3_free(message);
      throw StoreError("cannot write " + path_ + ": " + why);
    }
  }

  sqlite3_stmt* prepare(const char* sql) {
    sqlite3_stmt* statement = nullptr;
    if (sqlite3_prepare_v2(db_, sql, -1, &statement, nullptr) != SQLITE_OK) fail();
    return statement;
  }

  void step(sqlite3_stmt* statement) {
    const int rc = sqlite3_step(statement);
    sqlite3_reset(statement);
    if (rc != SQLITE_DONE && rc != SQLITE_ROW) fail();
  }

  sqlite3* handle() const { return db_; }

  [[noreturn]] void fail() {
    throw StoreError("cannot write " + path_ + ": " + sqlite3_errmsg(db_));
  }

 private:
  std::string path_;
  sqlite3* db_ = nullptr;
};

struct Statement {
  sqlite3_stmt* s;
  ~Statement() { sqlite3_finalize(s); }
};

}  // namespace

void writeBtlog(const GrootLog& log, const std::string& path) {
  std::string bytes = "BTCPP4-FileLogger2";
  bytes.push_back('\x01');  // protocol version
  putLittleEndian(bytes, static_cast<std::uint32_t>(log.tree_xml.size()), 4);
  bytes += log.tree_xml;
  putLittleEndian(bytes, static_cast<std::uint64_t>(log.start_unix_us), 8);
  // 9 bytes a transition: 6 of time since the start (us), 2 of uid, 1 of the new status (the
  // format has no previous status).
  for (const GrootTransition& t : log.transitions) {
    putLittleEndian(bytes, static_cast<std::uint64_t>(std::max<std::int64_t>(t.time_us, 0)), 6);
    putLittleEndian(bytes, t.uid, 2);
    bytes.push_back(static_cast<char>(t.status));
  }
  removeOldOutput(path);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw StoreError("cannot write " + path + ": " + std::strerror(errno));
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw StoreError("cannot write " + path + ": write failed");
}

void writeDb3(const GrootLog& log, const std::string& path) {
  removeOldOutput(path);
  Database db(path);
  // SqliteLogger's schema, column for column.
  db.exec(
      "CREATE TABLE IF NOT EXISTS Transitions (timestamp INTEGER PRIMARY KEY NOT NULL, "
      "session_id INTEGER NOT NULL, node_uid INTEGER NOT NULL, duration INTEGER, "
      "state INTEGER NOT NULL, extra_data VARCHAR);"
      "CREATE TABLE IF NOT EXISTS Nodes (session_id INTEGER NOT NULL, fullpath VARCHAR, "
      "node_uid INTEGER NOT NULL);"
      "CREATE TABLE IF NOT EXISTS Definitions (session_id INTEGER PRIMARY KEY AUTOINCREMENT, "
      "date TEXT NOT NULL, xml_tree TEXT NOT NULL);");
  db.exec("BEGIN");
  {
    Statement definition{db.prepare(
        "INSERT INTO Definitions (date, xml_tree) VALUES (datetime(?, 'unixepoch', 'localtime'), "
        "?)")};
    sqlite3_bind_int64(definition.s, 1, log.start_unix_us / 1000000);
    sqlite3_bind_text(definition.s, 2, log.tree_xml.c_str(), -1, SQLITE_TRANSIENT);
    db.step(definition.s);
  }
  const sqlite3_int64 session = sqlite3_last_insert_rowid(db.handle());
  {
    Statement node{db.prepare("INSERT INTO Nodes VALUES (?, ?, ?)")};
    for (const GrootNode& n : log.nodes) {
      sqlite3_bind_int64(node.s, 1, session);
      sqlite3_bind_text(node.s, 2, n.full_path.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_int(node.s, 3, n.uid);
      db.step(node.s);
    }
  }
  {
    Statement transition{db.prepare("INSERT INTO Transitions VALUES (?, ?, ?, ?, ?, ?)")};
    // Absolute microseconds, strictly increasing (the timestamp is the primary key), and the
    // time spent RUNNING on the transition that ends it, as SqliteLogger computes them.
    std::int64_t timestamp = 0;
    std::map<std::uint16_t, std::int64_t> running_since;
    for (const GrootTransition& t : log.transitions) {
      timestamp = std::max(timestamp + 1, log.start_unix_us + t.time_us);
      std::int64_t duration = 0;
      if (t.previous == kIdle && t.status == kRunning) running_since[t.uid] = timestamp;
      if (t.previous == kRunning && t.status != kRunning) {
        const auto it = running_since.find(t.uid);
        if (it != running_since.end()) duration = timestamp - it->second;
      }
      sqlite3_bind_int64(transition.s, 1, timestamp);
      sqlite3_bind_int64(transition.s, 2, session);
      sqlite3_bind_int(transition.s, 3, t.uid);
      sqlite3_bind_int64(transition.s, 4, duration);
      sqlite3_bind_int(transition.s, 5, t.status);
      sqlite3_bind_text(transition.s, 6, "", 0, SQLITE_STATIC);
      db.step(transition.s);
    }
  }
  db.exec("COMMIT");
}

}  // namespace evb::server
