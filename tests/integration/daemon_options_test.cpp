// smokevisd's start-up refusals: a second daemon on the same data directory or on an address in use,
// a port out of range, bad --max-concurrent-jobs / --log-level — each a clear message and a
// non-zero exit, leaving the running daemon and its data untouched. And jobs checkpointed at a
// shutdown (one running, one waiting for the scene) are counted as resumed by the restart.
#include <nlohmann/json.hpp>

#include "tests/integration/daemon_harness.h"

using namespace smokevis::test;
namespace v1 = smokevis::v1;

namespace {

// smokevisd that must refuse to start: rc -1 if it is still running after 20 s (it started).
ProcResult runDaemonExpectingExit(const std::vector<std::string>& args) {
  return runProgram("smokevisd", args, {}, {}, 20);
}

}  // namespace

TEST(DaemonOptions, ASecondDaemonOnTheSameDataDirectoryIsRefused) {
  TempDir t("lock");
  Daemon d(t.path / "data");
  d.start();
  // An upload in progress of the first daemon, and its address.
  fs::create_directories(d.dataDir() / "staging" / "abc");
  std::ofstream(d.dataDir() / "staging" / "abc" / "part.vdb") << "uploading";
  const std::string pid = readFileText(d.dataDir() / "smokevisd.lock");
  ASSERT_FALSE(pid.empty());
  const ProcResult r = runDaemonExpectingExit({"--listen", "127.0.0.1:0", "--data-dir", d.dataDir().string()});
  EXPECT_NE(r.rc, 0) << r.err;
  EXPECT_NE(r.rc, -1) << "a second smokevisd started on the same data directory";
  EXPECT_NE(r.err.find("data directory " + d.dataDir().string() + " is in use by another smokevisd (pid " +
                       pid.substr(0, pid.find('\n')) + ")"),
            std::string::npos)
      << r.err;
  EXPECT_TRUE(fs::exists(d.dataDir() / "staging" / "abc" / "part.vdb"));
  EXPECT_TRUE(fs::exists(d.dataDir() / "listen_address"));
  EXPECT_EQ(runClient({"--server", d.address(), "scene", "list"}).rc, 0);
  // kill -9 drops the lock with the process: the next daemon starts.
  d.kill9();
  d.start();
  EXPECT_EQ(d.terminate(), 0);
}

TEST(DaemonOptions, AnAddressInUseAndABadPortAreRefused) {
  TempDir t("ports");
  Daemon d(t.path / "a");
  d.start();
  ProcResult r = runDaemonExpectingExit({"--listen", d.address(), "--data-dir", (t.path / "b").string()});
  EXPECT_NE(r.rc, 0) << r.err;
  EXPECT_NE(r.rc, -1) << "a second smokevisd bound " << d.address() << " too";
  EXPECT_NE(r.err.find("cannot listen on " + d.address()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("in use"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(t.path / "b" / "listen_address"));
  EXPECT_EQ(runClient({"--server", d.address(), "scene", "list"}).rc, 0);

  for (const char* bad : {"127.0.0.1:99999", "127.0.0.1:-1", "127.0.0.1:http", "127.0.0.1"}) {
    r = runDaemonExpectingExit({"--listen", bad, "--data-dir", (t.path / "c").string()});
    EXPECT_EQ(r.rc, 2) << bad << ": " << r.err;
    EXPECT_NE(r.err.find("PORT in 0..65535"), std::string::npos) << bad << ": " << r.err;
  }
  EXPECT_EQ(d.terminate(), 0);
}

TEST(DaemonOptions, BadJobCountAndLogLevelAreRefused) {
  TempDir t("opts");
  const std::string dir = (t.path / "data").string();
  for (const char* n : {"0", "-1", "257"}) {
    const ProcResult r =
        runDaemonExpectingExit({"--listen", "127.0.0.1:0", "--data-dir", dir, "--max-concurrent-jobs", n});
    EXPECT_EQ(r.rc, 2) << n << ": " << r.err;
    EXPECT_NE(r.err.find("--max-concurrent-jobs"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("not in range 1 to 256"), std::string::npos) << r.err;
  }
  ProcResult r = runDaemonExpectingExit({"--listen", "127.0.0.1:0", "--data-dir", dir, "--log-level", "bogus"});
  EXPECT_EQ(r.rc, 2) << r.err;
  EXPECT_NE(r.err.find("--log-level"), std::string::npos) << r.err;
  std::ofstream(t.path / "cfg.json") << R"({"log_level": "verbose"})";
  r = runDaemonExpectingExit({"--listen", "127.0.0.1:0", "--data-dir", dir, "--config", (t.path / "cfg.json").string()});
  EXPECT_EQ(r.rc, 2) << r.err;
  EXPECT_NE(r.err.find("cfg.json: /log_level: expected one of trace"), std::string::npos) << r.err;
}

TEST(DaemonOptions, AJobWaitingForItsSceneAtShutdownIsCheckpointedAndResumed) {
  TempDir t("waiting");
  std::ofstream(t.path / "cfg.json") << R"({"drain_seconds": 0})";
  Daemon d(t.path / "data", {"--config", (t.path / "cfg.json").string(), "--max-concurrent-jobs", "2"});
  d.start();
  // Two jobs on the one scene: the second waits for the first (they share its cache).
  const fs::path study = writeStudy(t.path / "s", 400, 32, 16, R"(, "outputs": {"png": false, "luminance": false})");
  std::vector<std::string> ids;
  for (int i = 0; i < 2; ++i) {
    const ProcResult r = runClient({"--server", d.address(), "study", "submit", study.string()});
    ASSERT_EQ(r.rc, 0) << r.err;
    ids.push_back(lastLine(r.out));
  }
  auto state = [&](const std::string& id) { return getJob(d.channel(), id); };
  for (int i = 0; i < 100000 && !(state(ids[0]).state() == v1::JOB_STATE_RUNNING &&
                                   state(ids[1]).state() == v1::JOB_STATE_RUNNING && state(ids[0]).frames_done() >= 1);
       ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_EQ(state(ids[1]).state(), v1::JOB_STATE_RUNNING) << "both jobs must have started (one waiting for the scene)";
  ASSERT_NE(state(ids[0]).state(), v1::JOB_STATE_SUCCEEDED) << "the first job finished too soon; make it longer";
  EXPECT_EQ(d.terminate(), 0);
  const std::string stop_log = d.log();
  // Both checkpointed: the second either still waiting for the scene, or just given it.
  size_t checkpointed = 0;
  for (size_t p = 0; (p = stop_log.find("it resumes on restart", p)) != std::string::npos; ++p) ++checkpointed;
  EXPECT_EQ(checkpointed, 2u) << stop_log;
  d.start();
  const std::string start_log = d.log();
  EXPECT_NE(start_log.find("2 job(s) to run (2 interrupted by a shutdown or crash resume, 0 of them cut off by a crash)"),
            std::string::npos)
      << start_log;
  for (const std::string& id : ids) runClient({"--server", d.address(), "job", "cancel", id});
  EXPECT_EQ(d.terminate(), 0);
}
