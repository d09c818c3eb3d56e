// The durable journal: what is committed survives closing and reopening (the daemon restarting),
// RUNNING jobs come back QUEUED, frames are recorded once.
#include "server/journal.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <vector>

#include "tests/server/job_rows.h"

using namespace smokevis::server;
namespace fs = std::filesystem;

namespace {
struct TempDir {
  fs::path p;
  TempDir() {
    p = fs::temp_directory_path() / ("smokevis_journal_" + std::to_string(::getpid()) + "_" +
                                     ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(p);
    fs::create_directories(p);
  }
  ~TempDir() { fs::remove_all(p); }
};

using smokevis::server::testing::jobRow;
}  // namespace

TEST(Journal, JobsSurviveReopenAndRunningBecomesQueued) {
  TempDir t;
  const std::string path = (t.p / "journal.sqlite").string();
  {
    Journal j(path);
    JobRow a = jobRow("a", 0), b = jobRow("b", 5), c = jobRow("c", 0);
    j.insertJob(a);
    j.insertJob(b);
    j.insertJob(c);
    EXPECT_LT(a.seq, b.seq);
    EXPECT_LT(b.seq, c.seq);
    j.markRunning("a", "t1");
    j.markRunning("b", "t1");
    j.finishJob("b", JobState::Succeeded, "", "t2", R"({"wall_seconds":1})");
  }  // "crash": nothing but the file remains
  Journal j(path);
  EXPECT_EQ(j.requeueRunning(), 1);
  const auto rows = j.jobs();
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].id, "a");
  EXPECT_EQ(rows[0].state, JobState::Queued);
  EXPECT_EQ(rows[0].attempts, 1);
  EXPECT_EQ(rows[1].state, JobState::Succeeded);
  EXPECT_EQ(rows[1].stats_json, R"({"wall_seconds":1})");
  EXPECT_EQ(rows[1].priority, 5);
  EXPECT_EQ(rows[2].state, JobState::Queued);
  EXPECT_EQ(rows[2].attempts, 0);
  EXPECT_FALSE(j.job("zzz").has_value());
}

TEST(Journal, FramesAreIdempotentAndOrdered) {
  TempDir t;
  Journal j((t.p / "journal.sqlite").string());
  JobRow a = jobRow("a", 0);
  j.insertJob(a);
  FrameRow f;
  f.job_id = "a";
  f.index = 1;
  f.time = 2.5;
  f.width = 16;
  f.height = 8;
  f.files = {{"frame_0001_t002.500.exr", 1234, std::string(64, 'a')}};
  f.stats_json = "{}";
  j.insertFrame(f);
  FrameRow again = f;
  again.files[0].size = 999;  // a second report of the same frame keeps the first row
  j.insertFrame(again);
  f.index = 0;
  f.time = 0;
  j.insertFrame(f);
  const auto frames = j.frames("a");
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].index, 0);
  EXPECT_EQ(frames[1].index, 1);
  EXPECT_EQ(frames[1].files.at(0).size, 1234u);
  EXPECT_EQ(frames[1].width, 16);
  EXPECT_DOUBLE_EQ(frames[1].time, 2.5);
}

TEST(Journal, ScenesAndKeyframes) {
  TempDir t;
  const std::string path = (t.p / "journal.sqlite").string();
  {
    Journal j(path);
    j.upsertScene({"cornell", "upload", "/d/x", "scene.json", "abc", "t", 10});
    j.insertKeyframe({"cornell", "smoke", "density", "/d/k.vdb", 12.5, 100});
    j.upsertScene({"other", "path:x/scene.json", "/d/y", "scene.json", "def", "t", 20});
    j.deleteScene("other");
  }
  Journal j(path);
  const auto s = j.scenes();
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].id, "cornell");
  EXPECT_EQ(s[0].bytes, 10u);
  const auto k = j.keyframes("cornell");
  ASSERT_EQ(k.size(), 1u);
  EXPECT_DOUBLE_EQ(k[0].time, 12.5);
  // Replacing a scene drops the keyframes of its previous version.
  j.upsertScene({"cornell", "upload", "/d/z", "scene.json", "ghi", "t", 11});
  EXPECT_TRUE(j.keyframes("cornell").empty());
}

TEST(Journal, KeyframesComeBackInTheOrderTheyWereAdded) {
  // A restart replays them in this order; with an earlier journal's rows for one medium spelt two
  // ways ("" and "smoke") the later one must win after the restart as it did before.
  TempDir t;
  const std::string path = (t.p / "journal.sqlite").string();
  {
    Journal j(path);
    j.upsertScene({"corr", "upload", "/d/x", "scene.json", "abc", "t", 10});
    j.insertKeyframe({"corr", "smoke", "extinction", "/d/b.vdb", 90, 1});
    j.insertKeyframe({"corr", "", "extinction", "/d/a.vdb", 100, 1});
    j.insertKeyframe({"corr", "smoke", "extinction", "/d/c.vdb", 100, 1});
    j.insertKeyframe({"corr", "alpha", "extinction", "/d/d.vdb", 5, 1});
  }
  Journal j(path);
  std::vector<std::string> files;
  for (const auto& k : j.keyframes("corr")) files.push_back(k.file);
  EXPECT_EQ(files, (std::vector<std::string>{"/d/b.vdb", "/d/a.vdb", "/d/c.vdb", "/d/d.vdb"}));
}

TEST(Journal, RefusesAFileThatIsNotAJournal) {
  TempDir t;
  const auto p = t.p / "journal.sqlite";
  { std::ofstream(p) << "this is not sqlite"; }
  EXPECT_THROW(Journal(p.string()), std::runtime_error);
}
