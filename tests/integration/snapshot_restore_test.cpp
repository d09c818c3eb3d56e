// A cache snapshot holds every record kind the daemon holds (issue 5): an `aric` study on the smoke
// corridor (keyframes: spatio-temporal surface and volume records), a snapshot, a daemon restart,
// a restore, and the same study again reuses the records and creates and streams exactly what a
// daemon that kept its cache in memory does. A damaged snapshot is refused and the held cache kept.
// Real smokevisd on 127.0.0.1, real client, tiny images and few record samples.
#include <cstdio>

#include <nlohmann/json.hpp>

#include "tests/integration/daemon_harness.h"

using namespace smokevis::test;

namespace {

fs::path writeCorridorStudy(const fs::path& dir) {
  fs::create_directories(dir);
  const fs::path p = dir / "study.json";
  std::ofstream(p) << R"({"format": "smokevis-study/1", "name": "snap", "scene": {"id": "corr"}, "times": [0, 60],)"
                   << R"( "resolution": [16, 10], "spp": 1, "seed": 3, "method": "aric",)"
                   << R"( "accuracy": {"record_samples": 12}, "outputs": {"png": false, "luminance": false}})";
  return p;
}

nlohmann::json studyStats(const fs::path& out) { return nlohmann::json::parse(readFileText(out / "study_stats.json")); }

int recordsIn(const std::string& stats_out) {  // "... N records ..." from `cache stats` / `cache restore`
  const auto p = stats_out.find(" records");
  if (p == std::string::npos) return -1;
  size_t b = p;
  while (b > 0 && std::isdigit(static_cast<unsigned char>(stats_out[b - 1]))) --b;
  return b == p ? -1 : std::stoi(stats_out.substr(b, p - b));
}

}  // namespace

TEST(DaemonSnapshot, RestoredAfterARestartTheSameStudyReusesEveryRecordAndGivesTheSameFrames) {
  TempDir t("snapshot");
  const fs::path corridor = fs::path(sourceDir()) / "scenes/smoke-corridor/scene.json";
  const fs::path study = writeCorridorStudy(t.path / "s");
  Daemon d(t.path / "data");
  d.start();
  ProcResult r = runClient({"--server", d.address(), "scene", "load", corridor.string(), "--id", "corr"});
  ASSERT_EQ(r.rc, 0) << r.err;
  auto run = [&](const std::string& out) {
    const ProcResult s = runClient(
        {"--server", d.address(), "study", "submit", study.string(), "--wait", "--out", (t.path / out).string()});
    EXPECT_EQ(s.rc, 0) << s.err << d.log();
    return studyStats(t.path / out);
  };

  const auto first = run("first");
  ASSERT_EQ(first.at("cache"), "spatio-temporal") << first.dump(1);
  const int held = first.at("spatiotemporal").at("records_total").get<int>();
  ASSERT_GT(held, 0);
  r = runClient({"--server", d.address(), "cache", "snapshot", "corr", "--name", "s1"});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();

  // Control: the same study on the daemon that kept its cache in memory.
  const auto kept = run("kept");
  EXPECT_FALSE(kept.at("spatiotemporal").at("fresh_cache").get<bool>());

  // Restart (a new process: the scene is reloaded from the journal, its cache starts empty), restore.
  EXPECT_EQ(d.terminate(), 0);
  d.start();
  r = runClient({"--server", d.address(), "cache", "stats", "corr"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(recordsIn(r.out), 0) << r.out;
  r = runClient({"--server", d.address(), "cache", "restore", "corr", "s1"});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();
  EXPECT_EQ(recordsIn(r.out), held) << r.out;

  // A damaged copy of the snapshot is refused, naming the file, and the restored cache is kept.
  const fs::path dir = d.dataDir() / "snapshots" / "corr";
  const std::string bytes = readFileText(dir / "s1.svcache");
  std::ofstream(dir / "cut.svcache", std::ios::binary) << bytes.substr(0, bytes.size() * 2 / 3);
  r = runClient({"--server", d.address(), "cache", "restore", "corr", "cut"});
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("cut.svcache"), std::string::npos) << r.err;
  r = runClient({"--server", d.address(), "cache", "stats", "corr"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(recordsIn(r.out), held) << r.out;

  const auto restored = run("restored");
  EXPECT_FALSE(restored.at("spatiotemporal").at("fresh_cache").get<bool>()) << restored.dump(1);
  ASSERT_EQ(restored.at("frames").size(), first.at("frames").size());
  int created_first = 0, created_restored = 0, reused_restored = 0;
  for (size_t i = 0; i < restored.at("frames").size(); ++i) {
    const auto& f = first.at("frames").at(i).at("method_stats");
    const auto& k = kept.at("frames").at(i).at("method_stats");
    const auto& m = restored.at("frames").at(i).at("method_stats");
    std::printf("frame %zu: first created %d reused %d | kept in memory created %d reused %d | restored created %d "
                "reused %d\n",
                i, f.at("records_created").get<int>(), f.at("records_reused").get<int>(),
                k.at("records_created").get<int>(), k.at("records_reused").get<int>(),
                m.at("records_created").get<int>(), m.at("records_reused").get<int>());
    EXPECT_GT(m.at("records_reused").get<int>(), 0) << m.dump(1);
    // Exactly what the daemon that kept its cache in memory does with the same study.
    EXPECT_EQ(m.at("records_created"), k.at("records_created")) << "frame " << i;
    EXPECT_EQ(m.at("records_reused"), k.at("records_reused")) << "frame " << i;
    created_first += f.at("records_created").get<int>();
    created_restored += m.at("records_created").get<int>();
    reused_restored += m.at("records_reused").get<int>();
  }
  // Nothing is created again: the temporal cache's build repeats its fill passes at an instant until
  // its own records cover the view (cache/spatiotemporal_aric.cpp), so the same study over the same
  // keyframes finds everything it needs — in memory and after a restore alike.
  EXPECT_GT(created_first, 0);
  EXPECT_EQ(created_restored, 0) << "the restored cache was rebuilt rather than reused";
  EXPECT_GT(reused_restored, 0);
  // Pixel-identical to the frames of the daemon that kept its cache, and to the first run's.
  expectSameImages(t.path / "kept", t.path / "restored");
  expectSameImages(t.path / "first", t.path / "restored");
  EXPECT_EQ(d.terminate(), 0);
}
