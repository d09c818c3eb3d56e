// `smokevis keyframe add SCENE --fds CASE.smv` against a real smokevisd: the client converts every
// dump of the bundled FDS corridor (data/fds/corridor) and each arrives as a keyframe of the held
// scene at its FDS time; they survive a daemon restart.
#include <algorithm>
#include <vector>

#include "core/fds.h"
#include "tests/integration/daemon_harness.h"

namespace smokevis::test {
namespace {

std::vector<double> heldKeyframeTimes(const Daemon& d, const std::string& scene_id) {
  auto stub = v1::SceneService::NewStub(d.channel());
  grpc::ClientContext ctx;
  v1::ListScenesResponse resp;
  const grpc::Status s = stub->ListScenes(&ctx, {}, &resp);
  EXPECT_TRUE(s.ok()) << s.error_message();
  std::vector<double> times;
  for (const auto& sc : resp.scenes())
    if (sc.scene_id() == scene_id)
      for (const auto& k : sc.keyframes()) {
        EXPECT_GT(k.bytes(), 0u);
        times.push_back(k.time());
      }
  std::sort(times.begin(), times.end());
  return times;
}

TEST(DaemonFds, KeyframeAddFdsSendsEveryDump) {
  TempDir t("fdskf");
  Daemon d(t.path / "data");
  d.start();
  const std::string smv = std::string(SMOKEVIS_DATA_DIR) + "/fds/corridor/corridor.smv";
  ProcResult r = runClient({"--server", d.address(), "scene", "load",
                            (fs::path(sourceDir()) / "scenes/fds-corridor/scene.json").string(), "--id", "fds"});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();
  EXPECT_TRUE(heldKeyframeTimes(d, "fds").empty());

  // Every PLOT3D dump (the default source).
  r = runClient({"--server", d.address(), "keyframe", "add", "fds", "--fds", smv});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();
  const fds::FdsCase fc(smv);
  const std::vector<double> plot3d = fc.times(fds::Source::Plot3d);
  ASSERT_EQ(plot3d.size(), 6u);  // 10.03 ... 120.00 s
  std::vector<double> got = heldKeyframeTimes(d, "fds");
  ASSERT_EQ(got.size(), plot3d.size()) << r.out;
  for (size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i], plot3d[i], 1e-9) << i;
  EXPECT_NE(r.out.find("6 FDS keyframes (plot3d) added to scene fds"), std::string::npos) << r.out;

  // Two SMOKE3D frames, nearest 15 s and 45 s (SMOKE3D is written every second).
  r = runClient({"--server", d.address(), "keyframe", "add", "fds", "--fds", smv, "--source", "smoke3d", "--times",
                 "15,45"});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();
  got = heldKeyframeTimes(d, "fds");
  ASSERT_EQ(got.size(), 8u);
  EXPECT_EQ(std::count_if(got.begin(), got.end(), [](double x) { return std::abs(x - 15) < 0.05; }), 1);
  EXPECT_EQ(std::count_if(got.begin(), got.end(), [](double x) { return std::abs(x - 45) < 0.05; }), 1);

  // Usage errors exit with 2 and send nothing.
  r = runClient({"--server", d.address(), "keyframe", "add", "fds", "--fds", smv, "--time", "3"});
  EXPECT_EQ(r.rc, 2) << r.err;
  r = runClient({"--server", d.address(), "keyframe", "add", "fds", "--fds", "/nonexistent/case.smv"});
  EXPECT_EQ(r.rc, 2) << r.err;
  EXPECT_EQ(heldKeyframeTimes(d, "fds").size(), 8u);

  // The keyframes are journalled: a restarted daemon still holds them.
  EXPECT_EQ(d.terminate(), 0);
  d.start();
  EXPECT_EQ(heldKeyframeTimes(d, "fds").size(), 8u) << d.log();
  EXPECT_EQ(d.terminate(), 0);
}

}  // namespace
}  // namespace smokevis::test
