// The job queue at a daemon start (server/job_manager.cpp): a job cut off by a crash resumes, but
// one that has been started kMaxAttemptsAfterCrash times and was cut off again fails, so a job
// that crashes the daemon cannot do so at every restart.
#include "server/job_manager.h"

#include <gtest/gtest.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <filesystem>

#include "server/journal.h"
#include "server/scene_registry.h"
#include "tests/server/job_rows.h"

using namespace smokevis::server;
namespace fs = std::filesystem;

using smokevis::server::testing::jobRow;

TEST(JobManagerStart, AJobCutOffByACrashAtEachOfItsStartsFailsInsteadOfResuming) {
  for (const char* name : {"jobs", "scenes"})
    if (!spdlog::get(name)) spdlog::register_logger(std::make_shared<spdlog::logger>(name));
  const fs::path dir = fs::temp_directory_path() / ("smokevis_job_manager_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  ServerConfig config;
  config.data_dir = dir.string();
  {
    Journal journal((dir / "journal.sqlite").string());
    JobRow a = jobRow("crashing"), b = jobRow("cut-off-once");
    journal.insertJob(a);
    journal.insertJob(b);
    for (int i = 0; i < kMaxAttemptsAfterCrash; ++i) journal.markRunning("crashing", "t");  // 3 starts, each cut off
    journal.markRunning("cut-off-once", "t");
  }  // the daemon "crashed": both still RUNNING in the journal
  Journal journal((dir / "journal.sqlite").string());
  SceneRegistry scenes(journal, config);
  {
    JobManager jobs(journal, scenes, config);
    jobs.start();
    const auto a = jobs.view("crashing");
    ASSERT_TRUE(a);
    EXPECT_EQ(a->row.state, JobState::Failed);
    EXPECT_NE(a->row.error.find("not started again"), std::string::npos) << a->row.error;
    const auto b = jobs.view("cut-off-once");
    ASSERT_TRUE(b);
    // Resumed (it then fails on its own account: its scene is not held), not failed for crashing.
    EXPECT_EQ(b->row.error.find("not started again"), std::string::npos) << b->row.error;
    jobs.shutdown(0);
  }
  for (const JobRow& r : journal.jobs()) {
    if (r.id == "crashing") {
      EXPECT_EQ(r.state, JobState::Failed);  // journaled, not only in memory
    }
  }
  fs::remove_all(dir);
}
