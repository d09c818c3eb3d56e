// A visibility study submitted to smokevisd brings back its answer, not just its frames: rows.csv,
// rows.json and report.html stream to the client's --out folder after the frames, identical (rows)
// to the same study run in-process. Tiny: one instant of the bundled FDS corridor, two route points.
#include "core/digest.h"
#include "tests/integration/daemon_harness.h"

using namespace smokevis::test;

namespace {

fs::path writeVisibilityStudy(const fs::path& dir, const std::string& sign_object = "exit_sign") {
  fs::create_directories(dir);
  std::ofstream(dir / "signs_routes.json") << R"({"format": "smokevis-signs-routes/1", "v_max": 30, "step": 0.05,
  "signs": [{"id": "exit-door", "type": "emitting", "position": [9.98, 1.0, 2.2], "normal": [-1, 0, 0],
             "object": ")" << sign_object << R"("}],
  "routes": [{"id": "r", "points": [[2.0, 1.0, 0.0], [8.0, 1.0, 0.0]], "eye_height": 1.8, "spacing": 6.0}]})";
  const fs::path p = dir / "study.json";
  std::ofstream(p) << R"({"format": "smokevis-study/1", "name": "vis-it", "scene": ")"
                   << (fs::path(sourceDir()) / "scenes/fds-corridor/scene.json").string()
                   << R"(", "times": [30.01], "spp": 1, "seed": 5, "resolution": [16, 12],
  "outputs": {"png": false, "luminance": false},
  "visibility": {"signs_routes": "signs_routes.json", "resolution": [8, 8], "spp": 4, "frames": false, "exr": false}})";
  return p;
}

}  // namespace

TEST(DaemonVisibility, ResultsOfAVisibilityStudyStreamToTheClient) {
  TempDir t("visres");
  const fs::path study = writeVisibilityStudy(t.path / "s");
  ProcResult r = runClient({"study", study.string(), "--out", (t.path / "local").string(), "--quiet"});
  ASSERT_EQ(r.rc, 0) << r.err;
  ASSERT_TRUE(fs::exists(t.path / "local" / "rows.csv"));

  Daemon d(t.path / "data");
  d.start();
  r = runClient({"--server", d.address(), "study", "submit", study.string(), "--wait", "--out",
                 (t.path / "remote").string()});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();
  for (const char* f : {"rows.csv", "rows.json", "report.html", "study_stats.json"})
    EXPECT_TRUE(fs::exists(t.path / "remote" / f)) << f << " did not reach the client";
  const std::string rows = readFileText(t.path / "remote" / "rows.csv");
  EXPECT_NE(rows.find("exit-door"), std::string::npos) << rows;
  EXPECT_EQ(smokevis::sha256File((t.path / "remote" / "rows.csv").string()),
            smokevis::sha256File((t.path / "local" / "rows.csv").string()))
      << "daemon:\n" << rows << "in-process:\n" << readFileText(t.path / "local" / "rows.csv");
  expectSameImages(t.path / "local", t.path / "remote");
  EXPECT_EQ(d.terminate(), 0);
}

TEST(DaemonVisibility, ASignNamingNoSceneObjectIsRefusedBeforeAnythingRenders) {
  TempDir t("visobj");
  const fs::path study = writeVisibilityStudy(t.path / "s", "exit_sing");
  // In-process: the signs file is named, with the field in it; no frame is written.
  ProcResult r = runClient({"study", study.string(), "--out", (t.path / "local").string(), "--quiet"});
  EXPECT_EQ(r.rc, 2) << r.out << r.err;
  EXPECT_NE(r.err.find((t.path / "s" / "signs_routes.json").string() + ": /signs/0/object: no object named 'exit_sing'"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(t.path / "local") && !fs::is_empty(t.path / "local")) << "frames were rendered first";

  // Daemon: refused at submit (INVALID_ARGUMENT, exit 2), no job. The client sends the signs and
  // routes inlined in the study; the refusal still names the user's signs file and its field.
  Daemon d(t.path / "data");
  d.start();
  r = runClient({"--server", d.address(), "study", "submit", study.string()});
  EXPECT_EQ(r.rc, 2) << r.out << r.err;
  EXPECT_NE(r.err.find((t.path / "s" / "signs_routes.json").string() + ": /signs/0/object: no object named 'exit_sing'"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("submitted study"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find(d.dataDir().string()), std::string::npos) << "names the daemon's copy of the scene: " << r.err;
  r = runClient({"--server", d.address(), "job", "list"});
  EXPECT_EQ(r.out.find("j-"), std::string::npos) << r.out;
  EXPECT_EQ(d.terminate(), 0);
}
