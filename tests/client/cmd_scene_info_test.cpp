// `smokevis scene-info`: runs the real binary.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include "tests/client/run_cli.h"
#include "tests/common/corrupt_files.h"

namespace {

using smokevis::testing::CliResult;
using smokevis::testing::runCli;

}  // namespace

TEST(SceneInfo, CornellBoxSummaryInPhotometricUnits) {
  const CliResult r = runCli("scene-info --json " + std::string(SMOKEVIS_SOURCE_DIR) + "/scenes/cornell-box/scene.json");
  ASSERT_EQ(r.rc, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["triangles"], 38);
  ASSERT_EQ(j["lights"].size(), 1u);
  EXPECT_EQ(j["lights"][0]["kind"], "area");
  EXPECT_NEAR(j["lights"][0]["flux_lm"].get<double>(), 400, 0.01);
  EXPECT_NEAR(j["lights"][0]["luminance_cd_m2"].get<double>(), 400 / (3.14159265358979 * 0.01365), 0.5);
  EXPECT_EQ(j["camera"]["width"], 256);
}

TEST(SceneInfo, BadSceneExitsWithCode2AndNamesThePath) {
  const std::string f = testing::TempDir() + "/bad_scene.json";
  std::ofstream(f) << R"({"format": "smokevis-scene/1", "camera": {"position": [0,0,0], "look_at": [0,0,0], "vfov": 40}})";
  const CliResult r = runCli("scene-info " + f);
  EXPECT_EQ(r.rc, 2) << r.out;
  EXPECT_NE(r.out.find(f + ": /camera/look_at: look_at must differ from position"), std::string::npos) << r.out;
  const CliResult m = runCli("scene-info " + testing::TempDir() + "/no_such_scene.json");
  EXPECT_EQ(m.rc, 2);
  EXPECT_NE(m.out.find("no_such_scene.json: cannot open the scene file: no such file"), std::string::npos) << m.out;
}

// A keyframe that corrupts OpenVDB's heap while it is read (tests/common/corrupt_files.h). The
// in-process client reads the scene in a child process first, so this is an error naming the
// file, as the daemon gives.
TEST(SceneInfo, AKeyframeThatCrashesItsReaderIsAnErrorNamingItNotAnAbort) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(testing::TempDir()) / "crash_vdb_scene";
  const fs::path scene = smokevis::testing::writeSceneWithHeapCorruptingKeyframe(dir);
  const fs::path bad = dir / "smoke_1.vdb";
  const CliResult r = runCli("scene-info " + scene.string());
  EXPECT_EQ(r.rc, 2) << r.out;
  EXPECT_NE(r.out.find(bad.string() + ": could not be read safely"), std::string::npos) << r.out;
  // The same scene with its own keyframe back is read.
  fs::copy_file(fs::path(SMOKEVIS_SOURCE_DIR) / "scenes/smoke-corridor/smoke_1.vdb", bad,
                fs::copy_options::overwrite_existing);
  EXPECT_EQ(runCli("scene-info " + scene.string()).rc, 0);
}
