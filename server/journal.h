#pragma once
// The durable job journal: SQLite (WAL, synchronous=FULL) in DATA/journal.sqlite. A job is
// inserted — committed to disk — before SubmitStudy answers; a frame row is inserted after the
// frame's files are on disk and before the frame is reported. On start the daemon reads it back:
// RUNNING jobs become QUEUED again and resume, skipping their journaled frames; finished jobs are
// served from their rows and files. Also remembers held scenes and keyframes so they come back.
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

struct sqlite3;

namespace smokevis::server {

// Same numbers as smokevis.v1.JobState.
enum class JobState : int { Queued = 1, Running = 2, Succeeded = 3, Failed = 4, Cancelled = 5 };
inline bool isTerminal(JobState s) { return s == JobState::Succeeded || s == JobState::Failed || s == JobState::Cancelled; }
const char* jobStateName(JobState s);

struct JobRow {
  int64_t seq = 0;  // insertion order (FIFO tie-break)
  std::string id, scene_id, study_json, method, study_name;
  int priority = 0;
  JobState state = JobState::Queued;
  int frames_total = 0;
  std::string error;
  int attempts = 0;
  std::string submitted_at, started_at, finished_at;
  std::string stats_json;
};

struct FileRow {
  std::string path;  // relative to the job's directory
  uint64_t size = 0;
  std::string sha256;
};

struct FrameRow {
  std::string job_id;
  int index = 0;
  double time = 0;
  int width = 0, height = 0;
  std::vector<FileRow> files;
  std::string stats_json;
};

struct SceneRow {
  std::string id, source, dir, scene_file, digest, loaded_at;
  uint64_t bytes = 0;
};

struct KeyframeRow {
  std::string scene_id, medium, grid, file;
  double time = 0;
  uint64_t bytes = 0;
};

class Journal {
 public:
  explicit Journal(const std::string& path);  // opens or creates; throws std::runtime_error
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  // Jobs. insertJob fills row.seq.
  void insertJob(JobRow& row);
  void markRunning(const std::string& id, const std::string& started_at);  // attempts += 1
  void finishJob(const std::string& id, JobState state, const std::string& error, const std::string& finished_at,
                 const std::string& stats_json);
  void requeue(const std::string& id);  // back to QUEUED (checkpoint on shutdown)
  int requeueRunning();                 // at start: every RUNNING job -> QUEUED; returns how many
  std::optional<JobRow> job(const std::string& id);
  std::vector<JobRow> jobs();  // all, in seq order

  // Frames: idempotent (a frame journaled twice keeps its first row).
  void insertFrame(const FrameRow& frame);
  std::vector<FrameRow> frames(const std::string& job_id);  // by index

  // Scenes and keyframes held by the daemon.
  void upsertScene(const SceneRow& s);
  void deleteScene(const std::string& id);  // and its keyframes
  std::vector<SceneRow> scenes();
  void insertKeyframe(const KeyframeRow& k);
  std::vector<KeyframeRow> keyframes(const std::string& scene_id);

 private:
  void exec(const char* sql);
  sqlite3* db_ = nullptr;
  std::mutex mutex_;
  std::string path_;
};

}  // namespace smokevis::server
