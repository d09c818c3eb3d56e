// Attaching a smoke keyframe to a held scene (server/keyframes.cpp): a new time is added, the same
// smoke again changes nothing, other smoke at a held time is refused, and a failure to persist the
// keyframe (file move, journal row) leaves the scene exactly as it was.
#include "server/keyframes.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "core/error.h"
#include "core/media.h"
#include "core/scene_loader.h"
#include "tests/core/media_test_util.h"

using namespace smokevis;
using namespace smokevis::server;
namespace fs = std::filesystem;

namespace {
const fs::path kCorridor = fs::path(SMOKEVIS_SOURCE_DIR) / "scenes/smoke-corridor";

struct Held {
  HeldScene h;
  Held() {
    h.id = "corr";
    h.scene = std::make_unique<Scene>(loadScene((kCorridor / "scene.json").string()));
  }
  Medium& medium() { return *h.scene->media.at(0); }
};

KeyframeRow row(double time, const std::string& vdb) {
  KeyframeRow k;
  k.scene_id = "corr";
  k.time = time;
  k.grid = "extinction";
  k.file = (kCorridor / vdb).string();
  return k;
}
}  // namespace

TEST(AddKeyframe, ANewTimeIsAddedThenPersisted) {
  Held s;
  const size_t before = s.medium().keyframes().size();
  int persisted = 0;
  size_t seen_when_persisting = 0;
  const auto r = addKeyframeToScene(s.h, row(180, "smoke_2.vdb"), "", true, [&] {
    ++persisted;
    seen_when_persisting = s.medium().keyframes().size();
  });
  EXPECT_EQ(r, KeyframeAttach::Added);
  EXPECT_EQ(persisted, 1);
  EXPECT_EQ(seen_when_persisting, before + 1);  // journaled once the medium took it
  EXPECT_EQ(s.medium().keyframes().size(), before + 1);
  ASSERT_EQ(s.h.keyframes.size(), 1u);
  EXPECT_EQ(s.h.keyframes[0].medium, "smoke");  // the medium's real name, though the row said ""
  EXPECT_EQ(s.h.keyframes[0].time, 180);
}

TEST(AddKeyframe, AFailureToPersistLeavesTheSceneUnchanged) {
  Held s;
  const size_t before = s.medium().keyframes().size();
  EXPECT_THROW(addKeyframeToScene(s.h, row(180, "smoke_2.vdb"), "", true,
                                  [] { throw std::runtime_error("journal: disk I/O error"); }),
               std::runtime_error);
  EXPECT_EQ(s.medium().keyframes().size(), before);
  EXPECT_TRUE(s.h.keyframes.empty());
  // The scene JSON's own keyframe, listed as added: the same holds.
  EXPECT_THROW(addKeyframeToScene(s.h, row(0, "smoke_0.vdb"), "", true,
                                  [] { throw std::runtime_error("journal: disk I/O error"); }),
               std::runtime_error);
  EXPECT_TRUE(s.h.keyframes.empty());
  // And a later attempt that persists goes through.
  EXPECT_EQ(addKeyframeToScene(s.h, row(180, "smoke_2.vdb"), "", true, [] {}), KeyframeAttach::Added);
  EXPECT_EQ(s.medium().keyframes().size(), before + 1);
}

TEST(AddKeyframe, TheSameSmokeAgainChangesNothingAndIsNotPersisted) {
  Held s;
  ASSERT_EQ(addKeyframeToScene(s.h, row(180, "smoke_2.vdb")), KeyframeAttach::Added);
  const size_t before = s.medium().keyframes().size();
  int persisted = 0;
  EXPECT_EQ(addKeyframeToScene(s.h, row(180, "smoke_2.vdb"), "", true, [&] { ++persisted; }),
            KeyframeAttach::AlreadyHeld);
  EXPECT_EQ(persisted, 0);
  EXPECT_EQ(s.medium().keyframes().size(), before);
  EXPECT_EQ(s.h.keyframes.size(), 1u);
}

TEST(AddKeyframe, TheSceneFilesOwnKeyframeIsListedWithoutChangingTheMedium) {
  Held s;
  const size_t before = s.medium().keyframes().size();
  int persisted = 0;
  EXPECT_EQ(addKeyframeToScene(s.h, row(60, "smoke_1.vdb"), "", true, [&] { ++persisted; }),
            KeyframeAttach::Listed);
  EXPECT_EQ(persisted, 1);
  EXPECT_EQ(s.medium().keyframes().size(), before);
  EXPECT_EQ(s.h.keyframes.size(), 1u);
}

TEST(AddKeyframe, OtherSmokeAtAHeldTimeIsRefusedNamingTimeAndMedium) {
  Held s;
  int persisted = 0;
  try {
    addKeyframeToScene(s.h, row(60, "smoke_2.vdb"), "", true, [&] { ++persisted; });
    FAIL() << "other smoke at t=60 s was accepted";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("t=60 s"), std::string::npos) << m;
    EXPECT_NE(m.find("medium 'smoke'"), std::string::npos) << m;
  }
  EXPECT_EQ(persisted, 0);
  EXPECT_TRUE(s.h.keyframes.empty());
}

TEST(AddKeyframe, ReplayAtARestartReplacesAnEarlierRowOfTheSameTime) {
  Held s;
  ASSERT_EQ(addKeyframeToScene(s.h, row(180, "smoke_2.vdb"), "", false), KeyframeAttach::Added);
  ASSERT_EQ(addKeyframeToScene(s.h, row(180, "smoke_1.vdb"), "", false), KeyframeAttach::Added);
  ASSERT_EQ(s.h.keyframes.size(), 1u);
  EXPECT_EQ(fs::path(s.h.keyframes[0].file).filename(), "smoke_1.vdb");
}

TEST(AddKeyframe, ANonVdbFileIsAnInputErrorAndNothingIsPersisted) {
  Held s;
  const fs::path bad = fs::temp_directory_path() / ("smokevis_keyframes_bad_" + std::to_string(::getpid()) + ".vdb");
  { std::ofstream(bad) << "not a vdb"; }
  KeyframeRow k = row(180, "smoke_2.vdb");
  int persisted = 0;
  EXPECT_THROW(addKeyframeToScene(s.h, k, bad.string(), true, [&] { ++persisted; }), InputError);
  fs::remove(bad);
  EXPECT_EQ(persisted, 0);
  EXPECT_TRUE(s.h.keyframes.empty());
}

TEST(AddKeyframe, SmokeDenserThanTheLimitIsRefusedAndNeverPersisted) {
  Held s;
  const size_t before = s.medium().keyframes().size();
  const fs::path dense = fs::temp_directory_path() / ("smokevis_keyframes_dense_" + std::to_string(::getpid()) + ".vdb");
  // 2 x 10^4 1/m in one voxel: over Medium::kMaxExtinction, where free-flight steps would stall.
  smokevis::testing::writeGrids(dense.string(),
                                {smokevis::testing::makeGrid(4, 4, 4, 0.25, openvdb::Vec3d(0.5, 0.5, 0.5), [](const openvdb::Vec3d& p) {
                                   return p.x() < 0.7 && p.y() < 0.7 && p.z() < 0.7 ? 2e4f : 1.0f;
                                 })});
  int persisted = 0;
  try {
    addKeyframeToScene(s.h, row(180, "unused"), dense.string(), true, [&] { ++persisted; });
    FAIL() << "2e4 1/m was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("at most 10000 1/m"), std::string::npos) << e.what();
  }
  fs::remove(dense);
  EXPECT_EQ(persisted, 0);
  EXPECT_EQ(s.medium().keyframes().size(), before);
  EXPECT_TRUE(s.h.keyframes.empty());
}
