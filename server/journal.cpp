#include "server/journal.h"

#include <sqlite3.h>

#include <stdexcept>

#include <nlohmann/json.hpp>

namespace smokevis::server {
namespace {

// RAII prepared statement with positional binding.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql, -1, &s_, nullptr) != SQLITE_OK)
      throw std::runtime_error(std::string("journal: prepare failed: ") + sqlite3_errmsg(db));
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt& bind(int i, const std::string& v) {
    sqlite3_bind_text(s_, i, v.data(), int(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& bind(int i, int64_t v) {
    sqlite3_bind_int64(s_, i, v);
    return *this;
  }
  Stmt& bind(int i, int v) { return bind(i, int64_t(v)); }
  Stmt& bind(int i, double v) {
    sqlite3_bind_double(s_, i, v);
    return *this;
  }
  bool step() {
    const int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw std::runtime_error(std::string("journal: ") + sqlite3_errmsg(db_));
  }
  void run() { step(); }
  std::string text(int c) const {
    const unsigned char* t = sqlite3_column_text(s_, c);
    return t ? std::string(reinterpret_cast<const char*>(t), size_t(sqlite3_column_bytes(s_, c))) : std::string();
  }
  int64_t integer(int c) const { return sqlite3_column_int64(s_, c); }
  double real(int c) const { return sqlite3_column_double(s_, c); }

 private:
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
};

constexpr const char* kJobColumns =
    "seq, id, scene_id, study_json, method, study_name, priority, state, frames_total, error, attempts, "
    "submitted_at, started_at, finished_at, stats_json";

JobRow readJob(const Stmt& s) {
  JobRow r;
  r.seq = s.integer(0);
  r.id = s.text(1);
  r.scene_id = s.text(2);
  r.study_json = s.text(3);
  r.method = s.text(4);
  r.study_name = s.text(5);
  r.priority = int(s.integer(6));
  r.state = JobState(s.integer(7));
  r.frames_total = int(s.integer(8));
  r.error = s.text(9);
  r.attempts = int(s.integer(10));
  r.submitted_at = s.text(11);
  r.started_at = s.text(12);
  r.finished_at = s.text(13);
  r.stats_json = s.text(14);
  return r;
}

}  // namespace

const char* jobStateName(JobState s) {
  switch (s) {
    case JobState::Queued: return "queued";
    case JobState::Running: return "running";
    case JobState::Succeeded: return "succeeded";
    case JobState::Failed: return "failed";
    case JobState::Cancelled: return "cancelled";
  }
  return "unknown";
}

Journal::Journal(const std::string& path) : path_(path) {
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw std::runtime_error("journal: cannot open " + path + ": " + msg);
  }
  sqlite3_busy_timeout(db_, 5000);
  exec("PRAGMA journal_mode=WAL");
  exec("PRAGMA synchronous=FULL");  // a committed transaction survives power loss
  exec("PRAGMA foreign_keys=ON");
  exec(R"(CREATE TABLE IF NOT EXISTS meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
    INSERT OR IGNORE INTO meta VALUES('schema_version', '1');
    CREATE TABLE IF NOT EXISTS jobs(
      seq INTEGER PRIMARY KEY AUTOINCREMENT, id TEXT UNIQUE NOT NULL, scene_id TEXT NOT NULL,
      study_json TEXT NOT NULL, method TEXT NOT NULL, study_name TEXT NOT NULL, priority INTEGER NOT NULL,
      state INTEGER NOT NULL, frames_total INTEGER NOT NULL, error TEXT NOT NULL DEFAULT '',
      attempts INTEGER NOT NULL DEFAULT 0, submitted_at TEXT NOT NULL, started_at TEXT NOT NULL DEFAULT '',
      finished_at TEXT NOT NULL DEFAULT '', stats_json TEXT NOT NULL DEFAULT '');
    CREATE TABLE IF NOT EXISTS frames(
      job_id TEXT NOT NULL REFERENCES jobs(id), idx INTEGER NOT NULL, time REAL NOT NULL,
      width INTEGER NOT NULL, height INTEGER NOT NULL, files_json TEXT NOT NULL, stats_json TEXT NOT NULL,
      PRIMARY KEY(job_id, idx));
    CREATE TABLE IF NOT EXISTS scenes(
      id TEXT PRIMARY KEY, source TEXT NOT NULL, dir TEXT NOT NULL, scene_file TEXT NOT NULL,
      digest TEXT NOT NULL, bytes INTEGER NOT NULL, loaded_at TEXT NOT NULL);
    CREATE TABLE IF NOT EXISTS keyframes(
      scene_id TEXT NOT NULL, medium TEXT NOT NULL, time REAL NOT NULL, grid TEXT NOT NULL, file TEXT NOT NULL,
      bytes INTEGER NOT NULL, PRIMARY KEY(scene_id, medium, time));)");
  Stmt s(db_, "SELECT value FROM meta WHERE key='schema_version'");
  if (!s.step() || s.text(0) != "1")
    throw std::runtime_error("journal: " + path + " has an unknown schema version; refusing to use it");
}

Journal::~Journal() { sqlite3_close(db_); }

void Journal::exec(const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    std::string m = err ? err : "?";
    sqlite3_free(err);
    throw std::runtime_error("journal: " + m);
  }
}

void Journal::insertJob(JobRow& r) {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_,
         "INSERT INTO jobs(id, scene_id, study_json, method, study_name, priority, state, frames_total, "
         "submitted_at) VALUES(?,?,?,?,?,?,?,?,?)");
  s.bind(1, r.id).bind(2, r.scene_id).bind(3, r.study_json).bind(4, r.method).bind(5, r.study_name);
  s.bind(6, r.priority).bind(7, int(r.state)).bind(8, r.frames_total).bind(9, r.submitted_at);
  s.run();
  r.seq = sqlite3_last_insert_rowid(db_);
}

void Journal::markRunning(const std::string& id, const std::string& started_at) {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, "UPDATE jobs SET state=?, attempts=attempts+1, started_at=? WHERE id=?");
  s.bind(1, int(JobState::Running)).bind(2, started_at).bind(3, id).run();
}

void Journal::finishJob(const std::string& id, JobState state, const std::string& error,
                        const std::string& finished_at, const std::string& stats_json) {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, "UPDATE jobs SET state=?, error=?, finished_at=?, stats_json=? WHERE id=?");
  s.bind(1, int(state)).bind(2, error).bind(3, finished_at).bind(4, stats_json).bind(5, id).run();
}

void Journal::requeue(const std::string& id) {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, "UPDATE jobs SET state=? WHERE id=? AND state=?");
  s.bind(1, int(JobState::Queued)).bind(2, id).bind(3, int(JobState::Running)).run();
}

int Journal::requeueRunning() {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, "UPDATE jobs SET state=? WHERE state=?");
  s.bind(1, int(JobState::Queued)).bind(2, int(JobState::Running)).run();
  return sqlite3_changes(db_);
}

std::optional<JobRow> Journal::job(const std::string& id) {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, (std::string("SELECT ") + kJobColumns + " FROM jobs WHERE id=?").c_str());
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return readJob(s);
}

std::vector<JobRow> Journal::jobs() {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, (std::string("SELECT ") + kJobColumns + " FROM jobs ORDER BY seq").c_str());
  std::vector<JobRow> out;
  while (s.step()) out.push_back(readJob(s));
  return out;
}

void Journal::insertFrame(const FrameRow& f) {
  nlohmann::json files = nlohmann::json::array();
  for (const auto& x : f.files) files.push_back({{"path", x.path}, {"size", x.size}, {"sha256", x.sha256}});
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, "INSERT OR IGNORE INTO frames(job_id, idx, time, width, height, files_json, stats_json) "
              "VALUES(?,?,?,?,?,?,?)");
  s.bind(1, f.job_id).bind(2, f.index).bind(3, f.time).bind(4, f.width).bind(5, f.height);
  s.bind(6, files.dump()).bind(7, f.stats_json).run();
}

std::vector<FrameRow> Journal::frames(const std::string& job_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, "SELECT idx, time, width, height, files_json, stats_json FROM frames WHERE job_id=? ORDER BY idx");
  s.bind(1, job_id);
  std::vector<FrameRow> out;
  while (s.step()) {
    FrameRow f;
    f.job_id = job_id;
    f.index = int(s.integer(0));
    f.time = s.real(1);
    f.width = int(s.integer(2));
    f.height = int(s.integer(3));
    for (const auto& x : nlohmann::json::parse(s.text(4)))
      f.files.push_back({x.at("path").get<std::string>(), x.at("size").get<uint64_t>(), x.at("sha256").get<std::string>()});
    f.stats_json = s.text(5);
    out.push_back(std::move(f));
  }
  return out;
}

void Journal::upsertScene(const SceneRow& r) {
  std::lock_guard<std::mutex> lock(mutex_);
  exec("BEGIN IMMEDIATE");
  try {
    Stmt d(db_, "DELETE FROM keyframes WHERE scene_id=?");
    d.bind(1, r.id).run();
    Stmt s(db_, "INSERT OR REPLACE INTO scenes(id, source, dir, scene_file, digest, bytes, loaded_at) "
                "VALUES(?,?,?,?,?,?,?)");
    s.bind(1, r.id).bind(2, r.source).bind(3, r.dir).bind(4, r.scene_file).bind(5, r.digest);
    s.bind(6, int64_t(r.bytes)).bind(7, r.loaded_at).run();
    exec("COMMIT");
  } catch (...) {
    exec("ROLLBACK");
    throw;
  }
}

void Journal::deleteScene(const std::string& id) {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt d(db_, "DELETE FROM keyframes WHERE scene_id=?");
  d.bind(1, id).run();
  Stmt s(db_, "DELETE FROM scenes WHERE id=?");
  s.bind(1, id).run();
}

std::vector<SceneRow> Journal::scenes() {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, "SELECT id, source, dir, scene_file, digest, bytes, loaded_at FROM scenes ORDER BY id");
  std::vector<SceneRow> out;
  while (s.step())
    out.push_back({s.text(0), s.text(1), s.text(2), s.text(3), s.text(4), s.text(6), uint64_t(s.integer(5))});
  return out;
}

void Journal::insertKeyframe(const KeyframeRow& k) {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, "INSERT INTO keyframes(scene_id, medium, time, grid, file, bytes) VALUES(?,?,?,?,?,?)");
  s.bind(1, k.scene_id).bind(2, k.medium).bind(3, k.time).bind(4, k.grid).bind(5, k.file).bind(6, int64_t(k.bytes));
  s.run();
}

std::vector<KeyframeRow> Journal::keyframes(const std::string& scene_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, "SELECT medium, time, grid, file, bytes FROM keyframes WHERE scene_id=? ORDER BY rowid");
  s.bind(1, scene_id);
  std::vector<KeyframeRow> out;
  while (s.step()) {
    KeyframeRow k;
    k.scene_id = scene_id;
    k.medium = s.text(0);
    k.time = s.real(1);
    k.grid = s.text(2);
    k.file = s.text(3);
    k.bytes = uint64_t(s.integer(4));
    out.push_back(k);
  }
  return out;
}

}  // namespace smokevis::server
