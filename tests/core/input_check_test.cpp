// core/input_check: a file is read first in a child process (the real `smokevis --check-input`),
// so that a file which kills its reader is an InputError naming it, and the child's own input
// errors come back as they were raised.
#include "core/input_check.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "core/error.h"
#include "tests/common/corrupt_files.h"

namespace fs = std::filesystem;
using smokevis::InputError;
using smokevis::testing::writeHeapCorruptingVdb;
using smokevis::testing::writeSceneWithHeapCorruptingKeyframe;

namespace {

const fs::path kSource = SMOKEVIS_SOURCE_DIR;

InputError errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError";
  return InputError("", "", "");
}

struct ChildCheck : ::testing::Test {
  void SetUp() override { smokevis::setInputCheckExecutable(std::string(SMOKEVIS_BIN_DIR) + "/smokevis", "smokevis"); }
  void TearDown() override { smokevis::setInputCheckExecutable("", "smokevis"); }
};

}  // namespace

TEST_F(ChildCheck, AFileThatKillsItsReaderIsAnInputErrorNamingIt) {
  const fs::path dir = fs::path(testing::TempDir()) / "input_check_vdb";
  fs::create_directories(dir);
  const fs::path good = kSource / "scenes/smoke-corridor/smoke_1.vdb";
  EXPECT_NO_THROW(smokevis::checkVdbInChild(good.string(), "extinction"));
  const fs::path bad = writeHeapCorruptingVdb(dir / "bad.vdb");
  const InputError e = errorOf([&] { smokevis::checkVdbInChild(bad.string(), "extinction"); });
  EXPECT_EQ(e.file(), bad.string()) << e.what();
  EXPECT_NE(e.message().find("could not be read safely"), std::string::npos) << e.what();
  EXPECT_NE(e.message().find("signal"), std::string::npos) << e.what();
}

// The child marks the file it reads on a line of its stderr; a name with a line break, a '%' or
// the mark's own byte in it comes back whole.
TEST_F(ChildCheck, AFileNameWithALineBreakIsNamedWhole) {
  const fs::path dir = fs::path(testing::TempDir()) / "input_check_names";
  const fs::path bad = writeHeapCorruptingVdb(dir / "bad\nname 100%\x1e.vdb");
  const InputError e = errorOf([&] { smokevis::checkVdbInChild(bad.string(), "extinction"); });
  EXPECT_EQ(e.file(), bad.string()) << e.what();
  EXPECT_NE(e.message().find("could not be read safely"), std::string::npos) << e.what();
}

TEST_F(ChildCheck, TheChildsOwnInputErrorsComeBackWithTheirFileAndField) {
  const fs::path good = kSource / "scenes/smoke-corridor/smoke_1.vdb";
  const InputError e = errorOf([&] { smokevis::checkVdbInChild(good.string(), "no_such_grid"); });
  EXPECT_EQ(e.file(), good.string()) << e.what();
  EXPECT_EQ(e.field(), "grid 'no_such_grid'") << e.what();
  EXPECT_NE(e.message().find("no grid of that name; the file has: extinction"), std::string::npos) << e.what();

  const fs::path dir = fs::path(testing::TempDir()) / "input_check_scene";
  fs::create_directories(dir);
  std::ofstream(dir / "scene.json") << R"({"format": "smokevis-scene/1", "camera": {"position": [0,0,0], "look_at": [0,0,0], "vfov": 40}})";
  const InputError s = errorOf([&] { smokevis::checkSceneInChild((dir / "scene.json").string()); });
  EXPECT_EQ(s.file(), (dir / "scene.json").string()) << s.what();
  EXPECT_EQ(s.field(), "/camera/look_at") << s.what();
}

// A scene whose keyframe kills the child: the error names the keyframe the child was reading,
// not the scene that lists it.
TEST_F(ChildCheck, ASceneWhoseKeyframeKillsTheChildNamesTheKeyframe) {
  const fs::path dir = fs::path(testing::TempDir()) / "input_check_scene_vdb";
  const fs::path scene = writeSceneWithHeapCorruptingKeyframe(dir);
  const fs::path bad = dir / "smoke_1.vdb";
  const InputError e = errorOf([&] { smokevis::checkSceneInChild(scene.string()); });
  EXPECT_EQ(e.file(), bad.string()) << e.what();
  EXPECT_NE(e.message().find("could not be read safely"), std::string::npos) << e.what();
  // A corrupted heap can be noticed while a later file is read: the message says so.
  EXPECT_NE(e.message().find("or a file the scene " + scene.string() + " names before it"), std::string::npos)
      << e.what();
  fs::copy_file(kSource / "scenes/smoke-corridor/smoke_1.vdb", bad, fs::copy_options::overwrite_existing);
  EXPECT_NO_THROW(smokevis::checkSceneInChild(scene.string()));
}

TEST(InputCheck, WithoutAnExecutableTheChecksReadNothing) {
  // The unit tests of the parts that call the checks (and any program that does not set it) read
  // files in-process only: no child, so not even a missing file is reported here.
  EXPECT_NO_THROW(smokevis::checkSceneInChild("/nonexistent/scene.json"));
  EXPECT_NO_THROW(smokevis::checkVdbInChild("/nonexistent/k.vdb", "extinction"));
}
