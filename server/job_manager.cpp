#include "server/job_manager.h"

#include <filesystem>

#include <spdlog/spdlog.h>

#include "core/digest.h"
#include "core/error.h"
#include "study/study.h"
#include "study/study_runner.h"
#include "server/util.h"

namespace smokevis::server {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
std::shared_ptr<spdlog::logger> jlog() { return spdlog::get("jobs"); }

StudyLimits studyLimits(const Limits& l) {
  StudyLimits s;
  s.max_width = l.max_width;
  s.max_height = l.max_height;
  s.max_spp = l.max_spp;
  s.max_frames = l.max_frames;
  return s;
}
}  // namespace

JobManager::JobManager(Journal& journal, SceneRegistry& scenes, const ServerConfig& config)
    : journal_(journal), scenes_(scenes), config_(config) {}

JobManager::~JobManager() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    draining_ = true;
  }
  interrupt_ = true;
  queue_cv_.notify_all();
  for (auto& t : workers_)
    if (t.joinable()) t.join();
}

void JobManager::start() {
  // A job still RUNNING in the journal was cut off by a crash (a shutdown checkpoints it as
  // QUEUED). One started kMaxAttemptsAfterCrash times and cut off again may be what crashes the
  // daemon: it fails instead of taking the daemon down at every restart.
  int failed_after_crashes = 0;
  for (const JobRow& row : journal_.jobs())
    if (row.state == JobState::Running && row.attempts >= kMaxAttemptsAfterCrash) {
      journal_.finishJob(row.id, JobState::Failed,
                         "the daemon stopped without a shutdown (a crash or kill -9) while running this job, which "
                         "had been started " + std::to_string(row.attempts) +
                             " times: not started again, since it may be what stops the daemon (its log says more)",
                         nowIso(), "");
      ++failed_after_crashes;
      jlog()->error("job {}: cut off by a crash after {} starts; failed, not started again", row.id, row.attempts);
    }
  const int crashed = journal_.requeueRunning();  // running when the daemon died: no checkpoint
  size_t queued = 0, finished = 0, resumed = 0;
  for (JobRow& row : journal_.jobs()) {
    auto job = std::make_shared<Job>();
    job->v.row = row;
    job->v.frames = journal_.frames(row.id);
    job->v.dir = (fs::path(config_.data_dir) / "jobs" / row.id).string();
    job->v.progress = row.frames_total ? double(job->v.frames.size()) / row.frames_total : 0;
    if (row.state == JobState::Succeeded) job->v.progress = 1;
    std::lock_guard<std::mutex> lock(mutex_);
    if (row.state == JobState::Queued) {
      queue_.insert({-row.priority, row.seq, row.id});
      ++queued;
      resumed += row.attempts > 0;  // started before: checkpointed at a shutdown, or cut off by a crash
    } else {
      ++finished;
    }
    jobs_[row.id] = job;
  }
  jlog()->info("journal: {} job(s) to run ({} interrupted by a shutdown or crash resume, {} of them cut off by a "
               "crash), {} finished ({} failed now after repeated crashes)",
               queued, resumed, crashed, finished, failed_after_crashes);
  for (int i = 0; i < config_.max_concurrent_jobs; ++i) workers_.emplace_back([this] { workerLoop(); });
}

JobManager::Submitted JobManager::submit(const std::string& study_json, int priority, const std::string& method_override,
                                         const std::string& client) {
  if (priority < -100 || priority > 100) throw InputError("", "priority", "expected an integer in [-100, 100]");
  const Study study = parseStudyText(study_json, "submitted study", "", studyLimits(config_.limits));
  if (study.scene.id.empty())
    throw InputError("submitted study", "/scene", "must name a held scene: {\"id\": \"...\"} (upload it first)");
  auto held = scenes_.get(study.scene.id);
  if (!held) throw NotFoundError("scene '" + study.scene.id + "' is not held by the daemon; upload or load it first");
  const std::string method = method_override.empty() ? study.method : method_override;
  checkMethod(method, "submitted study");
  const std::vector<FrameSpec> frames = planFrames(study, *held->scene);
  for (const FrameSpec& f : frames) {
    if (f.camera.width > config_.limits.max_width || f.camera.height > config_.limits.max_height ||
        uint64_t(f.camera.width) * uint64_t(f.camera.height) > config_.limits.max_pixels)
      throw LimitError("frame resolution " + std::to_string(f.camera.width) + "x" + std::to_string(f.camera.height) +
                       " exceeds the daemon's limits (max_width, max_height, max_pixels)");
  }
  JobRow row;
  row.id = newJobId();
  row.scene_id = study.scene.id;
  Study canonical = study;
  canonical.method = method;
  row.study_json = studyToJson(canonical).dump();
  row.method = method;
  row.study_name = study.name;
  row.priority = priority;
  row.state = JobState::Queued;
  row.frames_total = int(frames.size());
  row.submitted_at = nowIso();
  std::lock_guard<std::mutex> lock(mutex_);  // held across the insert: queue length check is exact
  if (draining_) throw PreconditionError("the daemon is shutting down; submit again after it restarts");
  size_t active = 0;
  for (const auto& [id, j] : jobs_) active += !isTerminal(j->v.row.state);
  if (active >= config_.limits.max_queued_jobs)
    throw LimitError("the daemon has " + std::to_string(active) + " unfinished jobs (limit max_queued_jobs)");
  journal_.insertJob(row);  // durable before the job id is returned
  auto job = std::make_shared<Job>();
  job->v.row = row;
  job->v.dir = (fs::path(config_.data_dir) / "jobs" / row.id).string();
  jobs_[row.id] = job;
  queue_.insert({-priority, row.seq, row.id});
  queue_cv_.notify_one();
  jlog()->info("job {} submitted{}: study '{}' on scene '{}', {} frame(s), method {}, priority {}", row.id,
               client.empty() ? "" : " by " + client, row.study_name, row.scene_id, row.frames_total, method, priority);
  return {row.id, row.frames_total};
}

std::optional<JobView> JobManager::view(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  return it->second->v;
}

std::vector<JobView> JobManager::list(size_t limit, bool active_only) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<JobView> v;
  for (const auto& [id, j] : jobs_)
    if (!active_only || !isTerminal(j->v.row.state)) v.push_back(j->v);
  std::sort(v.begin(), v.end(), [](const JobView& a, const JobView& b) { return a.row.seq > b.row.seq; });
  if (v.size() > limit) v.resize(limit);
  return v;
}

JobView JobManager::cancel(const std::string& id) {
  std::shared_ptr<Job> job;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = jobs_.find(id);
    if (it == jobs_.end()) throw NotFoundError("no job '" + id + "'");
    job = it->second;
    if (isTerminal(job->v.row.state)) return job->v;
    job->cancel = true;
    if (job->v.row.state == JobState::Queued) {
      queue_.erase({-job->v.row.priority, job->v.row.seq, id});
    } else {
      jlog()->info("job {}: cancel requested; stopping at the next check", id);
      return job->v;  // the worker finishes it as CANCELLED
    }
  }
  finish(job, JobState::Cancelled, "cancelled before it started", "");
  return *view(id);
}

uint64_t JobManager::waitChange(const std::string& id, uint64_t seen, std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return seen;
  const Job* job = it->second.get();
  change_cv_.wait_for(lock, timeout, [&] { return job->v.version != seen; });
  return job->v.version;
}

void JobManager::bump(Job& job) {
  ++job.v.version;
  change_cv_.notify_all();
}

size_t JobManager::running() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return running_;
}

void JobManager::finish(const std::shared_ptr<Job>& job, JobState state, const std::string& error,
                        const std::string& stats) {
  const std::string at = nowIso();
  journal_.finishJob(job->v.row.id, state, error, at, stats);
  std::lock_guard<std::mutex> lock(mutex_);
  job->v.row.state = state;
  job->v.row.error = error;
  job->v.row.finished_at = at;
  job->v.row.stats_json = stats;
  if (state == JobState::Succeeded) job->v.progress = 1;
  job->v.eta_seconds = -1;
  bump(*job);
}

void JobManager::checkpoint(const std::shared_ptr<Job>& job, const std::string& why) {
  jlog()->info("job {}: {}; it resumes on restart", job->v.row.id, why);
  journal_.requeue(job->v.row.id);
  std::lock_guard<std::mutex> lock(mutex_);
  job->v.row.state = JobState::Queued;
  bump(*job);
}

void JobManager::workerLoop() {
  for (;;) {
    std::shared_ptr<Job> job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      queue_cv_.wait(lock, [&] { return draining_ || !queue_.empty(); });
      if (draining_) return;
      const auto [negp, seq, id] = *queue_.begin();
      queue_.erase(queue_.begin());
      job = jobs_.at(id);
      job->v.row.state = JobState::Running;
      job->v.row.attempts += 1;
      job->v.row.started_at = nowIso();
      ++running_;
      bump(*job);
    }
    try {
      journal_.markRunning(job->v.row.id, job->v.row.started_at);
      runJob(job);
    } catch (const std::exception& e) {  // runJob handles its own errors; this is the journal failing
      jlog()->error("job {}: {}", job->v.row.id, e.what());
    }
    std::lock_guard<std::mutex> lock(mutex_);
    --running_;
    change_cv_.notify_all();
  }
}

void JobManager::runJob(const std::shared_ptr<Job>& job) {
  const std::string id = job->v.row.id;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    auto held = scenes_.get(job->v.row.scene_id);
    if (!held)
      throw NotFoundError("scene '" + job->v.row.scene_id +
                          "' is no longer held (unloaded, or it failed to reload after a restart)");
    const Study study = parseStudyText(job->v.row.study_json, "job " + id, "", studyLimits(config_.limits));
    StudyRunOptions opt;
    opt.out_dir = job->v.dir;
    opt.method = job->v.row.method;
    opt.threads = config_.threads_per_job;
    opt.attempts = job->v.row.attempts;  // into study_stats.json too (docs/study-format.md)
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (const FrameRow& f : job->v.frames) {
        json st = f.stats_json.empty() ? json::object() : json::parse(f.stats_json);
        opt.done[f.index] = st;
      }
    }
    if (!opt.done.empty())
      jlog()->info("job {}: resuming (attempt {}), {} of {} frame(s) already done", id, job->v.row.attempts,
                   opt.done.size(), job->v.row.frames_total);
    auto last_log = std::chrono::steady_clock::now();
    opt.progress = [&](const StudyProgress& p) {
      const auto now = std::chrono::steady_clock::now();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        job->v.progress = p.fraction;
        job->v.eta_seconds = p.eta_seconds;
        if (now - job->last_bump > std::chrono::milliseconds(200)) {
          job->last_bump = now;
          bump(*job);
        }
      }
      if (now - last_log > std::chrono::seconds(5)) {
        last_log = now;
        jlog()->info("job {}: {:.1f}% ({} / {} frames), ETA {:.0f} s", id, 100 * p.fraction, p.frames_done,
                     p.frames_total, p.eta_seconds);
      }
      return !job->cancel && !interrupt_;
    };
    opt.on_frame = [&](const FrameOutput& f) {
      FrameRow row;
      row.job_id = id;
      row.index = f.index;
      row.time = f.time;
      row.width = f.width;
      row.height = f.height;
      for (const std::string& name : f.files) {
        const std::string path = (fs::path(job->v.dir) / name).string();
        row.files.push_back({name, uint64_t(fs::file_size(path)), sha256File(path)});
      }
      row.stats_json = f.stats.dump();
      journal_.insertFrame(row);  // the files are on disk (fsynced) already
      std::lock_guard<std::mutex> lock(mutex_);
      job->v.frames.push_back(std::move(row));
      std::sort(job->v.frames.begin(), job->v.frames.end(),
                [](const FrameRow& a, const FrameRow& b) { return a.index < b.index; });
      bump(*job);
    };
    // One job at a time per scene: the CacheState and the scene's media are not shared between writers.
    std::unique_lock<std::timed_mutex> work(held->work_mutex, std::defer_lock);
    while (!work.try_lock_for(std::chrono::milliseconds(200)))
      if (job->cancel || interrupt_) break;
    if (!work.owns_lock()) {
      if (job->cancel) finish(job, JobState::Cancelled, "cancelled", "");
      else checkpoint(job, "interrupted by shutdown while waiting for its scene");
      return;
    }
    const json cache_before = cacheStateStats(*held->cache);
    const StudyRunResult r = runStudy(study, *held->scene, *held->tracer, held->cache.get(), opt);
    const json cache_after = cacheStateStats(*held->cache);
    work.unlock();
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (r.cancelled && job->cancel) {
      jlog()->info("job {}: cancelled after {} frame(s)", id, r.frames.size());
      finish(job, JobState::Cancelled, "cancelled by request", "");
    } else if (r.cancelled) {
      checkpoint(job, "interrupted by shutdown after " + std::to_string(r.frames.size()) + " new frame(s)");
    } else {
      jlog()->info("job {}: succeeded, {} frame(s) rendered in {:.2f} s; cache records {} -> {} ({} bytes)", id,
                   r.frames.size(), secs, cache_before.value("records", 0), cache_after.value("records", 0),
                   cache_after.value("memory_bytes", 0));
      json stats = r.stats;
      stats["attempts"] = job->v.row.attempts;
      stats["cache"] = cache_after;
      finish(job, JobState::Succeeded, "", stats.dump());
    }
  } catch (const std::exception& e) {
    jlog()->warn("job {}: failed: {}", id, e.what());
    finish(job, JobState::Failed, e.what(), "");
  }
}

void JobManager::shutdown(double drain_seconds) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    draining_ = true;
  }
  queue_cv_.notify_all();
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(drain_seconds);
  for (;;) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (running_ == 0) break;
    if (std::chrono::steady_clock::now() >= until) {
      jlog()->info("shutdown: {} job(s) still running after {:.0f} s; checkpointing them", running_, drain_seconds);
      interrupt_ = true;
      break;
    }
    change_cv_.wait_for(lock, std::chrono::milliseconds(100));
  }
  for (auto& t : workers_)
    if (t.joinable()) t.join();
  workers_.clear();
}

}  // namespace smokevis::server
