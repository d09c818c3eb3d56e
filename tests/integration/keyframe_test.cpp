// Smoke keyframes added to a held scene over gRPC (`smokevis keyframe add`): the daemon renders with
// them exactly as the in-process engine renders the scene whose JSON lists the same keyframes, and
// they survive a kill -9 (journal). Real smokevisd on 127.0.0.1, real client, tiny images.
#include <nlohmann/json.hpp>

#include "tests/common/corrupt_files.h"
#include "tests/integration/daemon_harness.h"

using namespace smokevis::test;

namespace {

// scene_json: a JSON value for "scene" (a quoted path, or {"id": ...} for a scene the daemon holds).
fs::path writeCorridorStudy(const fs::path& dir, const std::string& scene_json) {
  fs::create_directories(dir);
  const fs::path p = dir / "study.json";
  std::ofstream(p) << R"({"format": "smokevis-study/1", "name": "kf", "scene": )" << scene_json
                   << R"(, "times": [90], "resolution": [24, 14], "spp": 2, "seed": 3, "method": "pt",)"
                   << R"( "outputs": {"png": false, "luminance": false}})";
  return p;
}

bool sameFirstFrame(const fs::path& a, const fs::path& b) {
  const auto x = smokevis::readSpectralExr((a / "frame_0000_t090.000.exr").string());
  const auto y = smokevis::readSpectralExr((b / "frame_0000_t090.000.exr").string());
  return x.width == y.width && x.height == y.height && x.pixels == y.pixels;
}

}  // namespace

TEST(DaemonKeyframes, AddedKeyframeRendersAsTheSceneThatListsItAndSurvivesKillDashNine) {
  TempDir t("keyframes");
  const fs::path scene = twoKeyframeCorridor(t.path / "scene");
  Daemon d(t.path / "data");
  d.start();
  ProcResult r = runClient({"--server", d.address(), "scene", "load", scene.string(), "--id", "corr"});
  ASSERT_EQ(r.rc, 0) << r.err;
  const fs::path remote_study = writeCorridorStudy(t.path / "rs", R"({"id": "corr"})");
  // The scene's path as a JSON string, appended piece by piece ("\"" + std::string trips GCC 12's
  // -Wrestrict false positive).
  std::string quoted = "\"";
  quoted += (fs::path(sourceDir()) / "scenes/smoke-corridor/scene.json").string();
  quoted += "\"";
  const fs::path local_study = writeCorridorStudy(t.path / "ls", quoted);

  // In-process reference: the bundled scene with all three keyframes.
  r = runClient({"study", local_study.string(), "--out", (t.path / "local").string(), "--quiet"});
  ASSERT_EQ(r.rc, 0) << r.err;

  // Before the keyframe at 120 s exists the smoke at 90 s is held at the 60 s keyframe: a different image.
  r = runClient({"--server", d.address(), "study", "submit", remote_study.string(), "--wait", "--out",
                 (t.path / "before").string()});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();
  EXPECT_FALSE(sameFirstFrame(t.path / "local", t.path / "before"))
      << "the 120 s keyframe makes no difference at 90 s: the test cannot see whether it arrives";

  r = runClient({"--server", d.address(), "keyframe", "add", "corr",
                 (fs::path(sourceDir()) / "scenes/smoke-corridor/smoke_2.vdb").string(), "--time", "120"});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();
  EXPECT_NE(r.out.find("t=120"), std::string::npos) << r.out;
  r = runClient({"--server", d.address(), "scene", "list"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("3 keyframes (1 added)"), std::string::npos) << r.out;

  r = runClient({"--server", d.address(), "study", "submit", remote_study.string(), "--wait", "--out",
                 (t.path / "after").string()});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();
  expectSameImages(t.path / "local", t.path / "after");

  // A bad keyframe is refused and the held scene keeps its three keyframes.
  std::ofstream(t.path / "bad.vdb") << "not a vdb";
  r = runClient({"--server", d.address(), "keyframe", "add", "corr", (t.path / "bad.vdb").string(), "--time", "180"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("OpenVDB"), std::string::npos) << r.err;

  // kill -9: the journal brings the scene back with its uploaded keyframe.
  d.kill9();
  d.start();
  r = runClient({"--server", d.address(), "scene", "list"});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();
  EXPECT_NE(r.out.find("3 keyframes (1 added)"), std::string::npos) << r.out;
  r = runClient({"--server", d.address(), "study", "submit", remote_study.string(), "--wait", "--out",
                 (t.path / "restarted").string()});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();
  expectSameImages(t.path / "local", t.path / "restarted");
  EXPECT_EQ(d.terminate(), 0);
}

TEST(DaemonKeyframes, AVdbThatCrashesItsReaderIsRefusedAndTheDaemonKeepsWhatItHolds) {
  TempDir t("crashvdb");
  const fs::path bad = smokevis::testing::writeHeapCorruptingVdb(t.path / "bad" / "corrupt.vdb");
  const fs::path scene = twoKeyframeCorridor(t.path / "scene");
  Daemon d(t.path / "data");
  d.start();
  ProcResult r = runClient({"--server", d.address(), "scene", "load", scene.string(), "--id", "corr"});
  ASSERT_EQ(r.rc, 0) << r.err;
  r = runClient({"--server", d.address(), "keyframe", "add", "corr", bad.string(), "--time", "180"});
  EXPECT_EQ(r.rc, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("could not be read safely"), std::string::npos) << r.err << d.log();
  EXPECT_NE(r.err.find("corrupt.vdb"), std::string::npos) << "names the user's file: " << r.err;
  // A scene whose own keyframe is that file: refused the same way.
  const fs::path scene2 = twoKeyframeCorridor(t.path / "scene2");
  fs::copy_file(bad, scene2.parent_path() / "smoke_1.vdb", fs::copy_options::overwrite_existing);
  r = runClient({"--server", d.address(), "scene", "load", scene2.string(), "--id", "corr2"});
  EXPECT_EQ(r.rc, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("could not be read safely"), std::string::npos) << r.err;
  // The daemon is up and holds what it held.
  r = runClient({"--server", d.address(), "scene", "list"});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();
  EXPECT_NE(r.out.find("corr"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("2 keyframes"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("corr2"), std::string::npos) << r.out;
  EXPECT_EQ(d.terminate(), 0);
}
