// The daemon keeps a scene's spatio-temporal cache between studies (issue 8): an `aric` study on
// smoke with keyframes builds spatio-temporal records; a keyframe added over gRPC afterwards extends
// the open records' lifetimes at the next study, which reuses the held records instead of starting
// afresh. Real smokevisd on 127.0.0.1, real client, tiny images.
#include <nlohmann/json.hpp>

#include "tests/integration/daemon_harness.h"

using namespace smokevis::test;

namespace {

fs::path writeStudy(const fs::path& dir, const std::string& times) {
  fs::create_directories(dir);
  const fs::path p = dir / "study.json";
  std::ofstream(p) << R"({"format": "smokevis-study/1", "name": "st", "scene": {"id": "corr"}, "times": )" << times
                   << R"(, "resolution": [24, 14], "spp": 1, "seed": 3, "method": "aric",)"
                   << R"( "accuracy": {"record_samples": 16}, "outputs": {"png": false, "luminance": false}})";
  return p;
}

nlohmann::json studyStats(const fs::path& out) {
  return nlohmann::json::parse(readFileText(out / "study_stats.json"));
}

}  // namespace

TEST(DaemonSpatioTemporal, AddedKeyframeExtendsTheHeldRecordsAtTheNextStudy) {
  TempDir t("spatiotemporal");
  const fs::path scene = twoKeyframeCorridor(t.path / "scene");
  Daemon d(t.path / "data");
  d.start();
  ProcResult r = runClient({"--server", d.address(), "scene", "load", scene.string(), "--id", "corr"});
  ASSERT_EQ(r.rc, 0) << r.err;

  r = runClient({"--server", d.address(), "study", "submit", writeStudy(t.path / "s1", "[0, 30, 60]").string(),
                 "--wait", "--out", (t.path / "first").string()});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();
  const auto first = studyStats(t.path / "first");
  EXPECT_EQ(first.at("cache"), "spatio-temporal");
  EXPECT_TRUE(first.at("spatiotemporal").at("fresh_cache").get<bool>());
  const int held = first.at("spatiotemporal").at("records_total").get<int>();
  ASSERT_GT(held, 0);
  EXPECT_EQ(first.at("frames").size(), 3u);

  r = runClient({"--server", d.address(), "cache", "stats", "corr"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("aric.spatiotemporal.surface"), std::string::npos) << r.out;

  r = runClient({"--server", d.address(), "keyframe", "add", "corr",
                 (fs::path(sourceDir()) / "scenes/smoke-corridor/smoke_2.vdb").string(), "--time", "120"});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();

  r = runClient({"--server", d.address(), "study", "submit", writeStudy(t.path / "s2", "[60, 90, 120]").string(),
                 "--wait", "--out", (t.path / "second").string()});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();
  const auto second = studyStats(t.path / "second");
  EXPECT_FALSE(second.at("spatiotemporal").at("fresh_cache").get<bool>()) << second.dump(1);
  EXPECT_EQ(second.at("spatiotemporal").at("keyframes").get<int>(), 3);
  EXPECT_GT(second.at("records_extended").get<int>(), 0) << second.dump(1);
  // The instant at 60 s was built by the first study: it reuses the held records and creates (almost)
  // none (the volume fill's chi test now sees the records' own values, not the values its first
  // placement computed: a record or two may differ).
  const auto& f60 = second.at("frames").at(0).at("method_stats");
  EXPECT_GT(f60.at("records_reused").get<int>(), 0);
  EXPECT_LE(50 * f60.at("records_created").get<int>(), f60.at("records_reused").get<int>()) << f60.dump(1);
  EXPECT_EQ(d.terminate(), 0);
}
