#pragma once
// Jobs: a queue ordered by priority (higher first), FIFO among equals, and `max_concurrent_jobs`
// worker threads that each run one study at a time through study/ (which parallelises each frame
// with TBB). Every state change is journaled first; watchers wait on a version counter.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "server/config.h"
#include "server/journal.h"
#include "server/scene_registry.h"

namespace smokevis::server {

struct JobView {
  JobRow row;
  std::vector<FrameRow> frames;  // finished, by index
  double progress = 0;
  double eta_seconds = -1;
  uint64_t version = 0;
  std::string dir;  // DATA/jobs/<id>
};

// A job found running at start (cut off by a crash) that has been started this many times fails
// instead of being resumed: a job that crashes the daemon must not do so at every restart.
inline constexpr int kMaxAttemptsAfterCrash = 3;

class JobManager {
 public:
  JobManager(Journal& journal, SceneRegistry& scenes, const ServerConfig& config);
  ~JobManager();

  // Reads the journal (RUNNING -> QUEUED: they resume) and starts the workers.
  void start();

  struct Submitted {
    std::string id;
    int frames = 0;
  };
  // Validates (InputError, LimitError, NotFoundError), journals, enqueues.
  Submitted submit(const std::string& study_json, int priority, const std::string& method,
                   const std::string& client);
  std::optional<JobView> view(const std::string& id) const;
  std::vector<JobView> list(size_t limit, bool active_only) const;
  JobView cancel(const std::string& id);
  // Waits until job `id` changes past `seen_version` (or timeout); returns its current version.
  uint64_t waitChange(const std::string& id, uint64_t seen_version, std::chrono::milliseconds timeout) const;

  // SIGTERM: no new job starts; running jobs get `drain_seconds` to finish, then are interrupted
  // at the next frame boundary and left QUEUED in the journal (they resume on restart).
  void shutdown(double drain_seconds);
  size_t running() const;

 private:
  struct Job {
    JobView v;
    std::atomic<bool> cancel{false};
    std::chrono::steady_clock::time_point last_bump{};
  };
  void workerLoop();
  void runJob(const std::shared_ptr<Job>& job);
  void bump(Job& job);  // caller holds mutex_
  // Shutdown interrupted a running job: QUEUED in the journal and in memory; it resumes on restart.
  void checkpoint(const std::shared_ptr<Job>& job, const std::string& why);
  void finish(const std::shared_ptr<Job>& job, JobState state, const std::string& error, const std::string& stats);

  Journal& journal_;
  SceneRegistry& scenes_;
  const ServerConfig& config_;
  mutable std::mutex mutex_;
  std::condition_variable queue_cv_;
  mutable std::condition_variable change_cv_;
  std::map<std::string, std::shared_ptr<Job>> jobs_;
  std::set<std::tuple<int, int64_t, std::string>> queue_;  // (-priority, seq, id)
  std::vector<std::thread> workers_;
  size_t running_ = 0;
  bool draining_ = false;
  std::atomic<bool> interrupt_{false};
};

}  // namespace smokevis::server
