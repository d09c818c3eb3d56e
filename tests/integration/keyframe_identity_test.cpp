// Keyframes added over gRPC keep their identity: ListScenes never sees a keyframe half-added; two
// keyframes whose times agree to 4 decimals are two files; the medium is recorded by its real name;
// a time the medium already has is refused when the smoke differs (it would silently replace smoke)
// and changes nothing when it is the same, the same before and after a restart; errors name the user's file, not the daemon's copy. Real smokevisd, real client.
#include <atomic>
#include <thread>

#include <nlohmann/json.hpp>

#include "tests/integration/daemon_harness.h"

using namespace smokevis::test;
namespace v1 = smokevis::v1;

namespace {

fs::path corridorStudy(const fs::path& dir, double time) {
  fs::create_directories(dir);
  const fs::path p = dir / "study.json";
  std::ofstream(p) << R"({"format": "smokevis-study/1", "name": "kfid", "scene": {"id": "corr"}, "times": [)" << time
                   << R"(], "resolution": [24, 14], "spp": 2, "seed": 3, "method": "pt",)"
                   << R"( "outputs": {"png": false, "luminance": false}})";
  return p;
}

std::string vdb(int i) { return (fs::path(sourceDir()) / "scenes/smoke-corridor" / ("smoke_" + std::to_string(i) + ".vdb")).string(); }

v1::KeyframeInfo addByServerPath(const Daemon& d, const std::string& rel, double time, grpc::Status* status) {
  auto stub = v1::SceneService::NewStub(d.channel());
  grpc::ClientContext ctx;
  v1::KeyframeInfo info;
  auto w = stub->AddKeyframe(&ctx, &info);
  v1::KeyframeUploadMessage m;
  m.mutable_begin()->set_scene_id("corr");
  m.mutable_begin()->set_time(time);
  m.mutable_begin()->set_server_path(rel);
  w->Write(m);
  v1::KeyframeUploadMessage e;
  e.mutable_end();
  w->Write(e);
  w->WritesDone();
  *status = w->Finish();
  return info;
}

// Starts `d` holding the corridor with its keyframes at 0 and 60 s (its copy in t/scene) as "corr".
void startHoldingCorridor(const TempDir& t, Daemon& d) {
  const fs::path scene = twoKeyframeCorridor(t.path / "scene");
  d.start();
  const ProcResult r = runClient({"--server", d.address(), "scene", "load", scene.string(), "--id", "corr"});
  ASSERT_EQ(r.rc, 0) << r.err;
}

// Adds the corridor's third keyframe file at t = 90 s to "corr" (`keyframe add`, the real client).
void addKeyframeAt90(const Daemon& d) {
  const ProcResult r = runClient({"--server", d.address(), "keyframe", "add", "corr", vdb(2), "--time", "90"});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();
}

}  // namespace

TEST(DaemonKeyframeIdentity, ListScenesNeverSeesAHalfAddedKeyframe) {
  TempDir t("kfrace");
  Daemon d(t.path / "data", {"--scene-root", t.path.string()});
  startHoldingCorridor(t, d);
  std::atomic<bool> done{false};
  std::atomic<int> lists{0}, torn{0};
  std::thread lister([&] {
    auto stub = v1::SceneService::NewStub(d.channel());
    while (!done) {
      grpc::ClientContext ctx;
      v1::ListScenesResponse resp;
      if (!stub->ListScenes(&ctx, {}, &resp).ok()) continue;
      ++lists;
      for (const auto& s : resp.scenes())
        if (s.media_keyframes() != 2u + uint32_t(s.keyframes_size())) ++torn;
    }
  });
  for (int i = 0; i < 12; ++i) {
    grpc::Status st;
    addByServerPath(d, "scene/smoke_1.vdb", 130 + i, &st);
    ASSERT_TRUE(st.ok()) << st.error_message() << d.log();
  }
  done = true;
  lister.join();
  EXPECT_GT(lists.load(), 0);
  EXPECT_EQ(torn.load(), 0) << "ListScenes counted a keyframe in the media that its keyframe list did not have";
  EXPECT_EQ(d.terminate(), 0);
}

TEST(DaemonKeyframeIdentity, NearTimesDefaultMediumAndDuplicatesAreTheSameAfterARestart) {
  TempDir t("kfid");
  Daemon d(t.path / "data");
  startHoldingCorridor(t, d);
  ProcResult r;
  // Equal to 4 decimals, different smoke; the first for the default medium (""), the second by name.
  r = runClient({"--server", d.address(), "keyframe", "add", "corr", vdb(2), "--time", "100.00001"});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();
  r = runClient({"--server", d.address(), "keyframe", "add", "corr", vdb(0), "--time", "100.00002", "--medium", "smoke"});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();

  // A time the medium already has with other smoke — an added one (under either spelling of the
  // medium) or one of the scene JSON's — is refused and changes nothing.
  struct Dup {
    int vdb;
    std::vector<std::string> args;
  };
  for (const Dup& dup : {Dup{1, {"--time", "100.00001", "--medium", "smoke"}}, Dup{1, {"--time", "100.00002"}},
                         Dup{2, {"--time", "60"}}}) {
    std::vector<std::string> args{"--server", d.address(), "keyframe", "add", "corr", vdb(dup.vdb)};
    args.insert(args.end(), dup.args.begin(), dup.args.end());
    r = runClient(args);
    EXPECT_EQ(r.rc, 2) << dup.args[1] << ": " << r.out << r.err;
    EXPECT_NE(r.err.find("medium 'smoke' of scene 'corr' already has a keyframe at t=" + dup.args[1] +
                         " s with other smoke"),
              std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find("new scene id"), std::string::npos) << r.err;
  }
  // The same smoke again (a retried upload) changes nothing.
  r = runClient({"--server", d.address(), "keyframe", "add", "corr", vdb(2), "--time", "100.00001"});
  EXPECT_EQ(r.rc, 0) << r.err;
  r = runClient({"--server", d.address(), "scene", "list"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("4 keyframes (2 added)"), std::string::npos) << r.out;
  {
    auto stub = v1::SceneService::NewStub(d.channel());
    grpc::ClientContext ctx;
    v1::ListScenesResponse resp;
    ASSERT_TRUE(stub->ListScenes(&ctx, {}, &resp).ok());
    ASSERT_EQ(resp.scenes_size(), 1);
    ASSERT_EQ(resp.scenes(0).keyframes_size(), 2);
    for (const auto& k : resp.scenes(0).keyframes()) EXPECT_EQ(k.medium(), "smoke");
    EXPECT_NE(resp.scenes(0).keyframes(0).file(), resp.scenes(0).keyframes(1).file());
  }
  // The scene JSON's own 60 s smoke sent again is accepted and listed as added; the medium keeps 4.
  r = runClient({"--server", d.address(), "keyframe", "add", "corr", vdb(1), "--time", "60"});
  EXPECT_EQ(r.rc, 0) << r.err;
  r = runClient({"--server", d.address(), "scene", "list"});
  EXPECT_NE(r.out.find("4 keyframes (3 added)"), std::string::npos) << r.out;
  // Between the 60 s keyframe and the ones at ~100 s: the image depends on which smoke is at 100.00001 s.
  const fs::path study = corridorStudy(t.path / "study", 90);
  r = runClient({"--server", d.address(), "study", "submit", study.string(), "--wait", "--out", (t.path / "before").string()});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();

  d.kill9();
  d.start();
  r = runClient({"--server", d.address(), "scene", "list"});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();
  EXPECT_NE(r.out.find("4 keyframes (3 added)"), std::string::npos) << r.out;
  r = runClient({"--server", d.address(), "keyframe", "add", "corr", vdb(1), "--time", "100.00001"});
  EXPECT_EQ(r.rc, 2) << r.out << r.err;
  r = runClient({"--server", d.address(), "keyframe", "add", "corr", vdb(0), "--time", "100.00002"});
  EXPECT_EQ(r.rc, 0) << r.out << r.err;
  r = runClient({"--server", d.address(), "scene", "list"});
  EXPECT_NE(r.out.find("4 keyframes (3 added)"), std::string::npos) << r.out;
  r = runClient({"--server", d.address(), "study", "submit", study.string(), "--wait", "--out", (t.path / "after").string()});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();
  expectSameImages(t.path / "before", t.path / "after");
  EXPECT_EQ(d.terminate(), 0);
}

TEST(DaemonKeyframeIdentity, ErrorsNameTheUsersFileAndTheValidTimeRange) {
  TempDir t("kferr");
  Daemon d(t.path / "data");
  startHoldingCorridor(t, d);
  ProcResult r;
  std::ofstream(t.path / "bad.vdb") << "not a vdb";
  r = runClient({"--server", d.address(), "keyframe", "add", "corr", (t.path / "bad.vdb").string(), "--time", "180"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("uploaded keyframe bad.vdb"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("OpenVDB"), std::string::npos) << r.err;
  // A real VDB without the named grid: OpenVDB's reader names the file too.
  r = runClient({"--server", d.address(), "keyframe", "add", "corr", vdb(2), "--time", "180", "--grid", "nope"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("uploaded keyframe smoke_2.vdb"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find(".part"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find(d.dataDir().string()), std::string::npos) << r.err;
  r = runClient({"--server", d.address(), "keyframe", "add", "corr", vdb(2), "--time", "1e300"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("expected a simulation time in [0, 1e9] s"), std::string::npos) << r.err;
  r = runClient({"--server", d.address(), "scene", "list"});
  EXPECT_NE(r.out.find("2 keyframes (0 added)"), std::string::npos) << r.out;
  EXPECT_EQ(d.terminate(), 0);
}

// A held scene that keyframes were added to is no longer what its file says: a study naming the
// file under that id is refused (it would render the added smoke), and so is loading the file or a
// changed copy under that id (it would drop the added keyframes); the held scene keeps them.
TEST(DaemonKeyframeIdentity, TheFileOfASceneWithAddedKeyframesNeitherPassesForItNorReplacesIt) {
  TempDir t("kffile");
  Daemon d(t.path / "data");
  startHoldingCorridor(t, d);
  ASSERT_NO_FATAL_FAILURE(addKeyframeAt90(d));
  ProcResult r;
  const fs::path scene = t.path / "scene" / "scene.json";
  const fs::path by_file = t.path / "byfile" / "study.json";
  fs::create_directories(by_file.parent_path());
  std::ofstream(by_file) << R"({"format": "smokevis-study/1", "name": "byfile", "scene": ")" << scene.string()
                         << R"(", "times": [90], "resolution": [8, 6], "spp": 1, "method": "pt"})";
  r = runClient({"--server", d.address(), "study", "submit", by_file.string(), "--scene-id", "corr"});
  EXPECT_NE(r.rc, 0) << r.out;
  EXPECT_NE(r.err.find("1 keyframe added by `keyframe add`"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("another id"), std::string::npos) << r.err;
  r = runClient({"--server", d.address(), "scene", "load", scene.string(), "--id", "corr"});
  EXPECT_NE(r.rc, 0) << r.out;
  std::ofstream(scene, std::ios::app) << "\n";  // a changed file: it would replace the held scene
  r = runClient({"--server", d.address(), "scene", "load", scene.string(), "--id", "corr"});
  EXPECT_NE(r.rc, 0) << r.out;
  EXPECT_NE(r.err.find("would drop them"), std::string::npos) << r.err;
  r = runClient({"--server", d.address(), "scene", "list"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("(1 added)"), std::string::npos) << r.out;
  // Under another id the file is uploaded as it is.
  r = runClient({"--server", d.address(), "study", "submit", by_file.string(), "--scene-id", "corr-file", "--wait",
                 "--out", (t.path / "out").string()});
  EXPECT_EQ(r.rc, 0) << r.err << d.log();
  EXPECT_EQ(d.terminate(), 0);
}

// The daemon's copies of a scene go with it: `scene unload` removes DATA/scenes/<id>/ (uploaded
// files and added keyframes), and a refused upload leaves no empty folder behind.
TEST(DaemonKeyframeIdentity, UnloadRemovesTheDaemonsCopiesAndARefusedUploadLeavesNothing) {
  TempDir t("kfunload");
  Daemon d(t.path / "data");
  startHoldingCorridor(t, d);
  ASSERT_NO_FATAL_FAILURE(addKeyframeAt90(d));
  ProcResult r;
  const fs::path own = d.dataDir() / "scenes" / "corr";
  ASSERT_TRUE(fs::exists(own / "keyframes"));
  r = runClient({"--server", d.address(), "scene", "unload", "corr"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_FALSE(fs::exists(own));
  r = runClient({"--server", d.address(), "scene", "list"});
  EXPECT_EQ(r.out.find("corr"), std::string::npos) << r.out;
  // Loaded again: the file's own keyframes only.
  r = runClient({"--server", d.address(), "scene", "load", (t.path / "scene" / "scene.json").string(), "--id", "corr"});
  ASSERT_EQ(r.rc, 0) << r.err;
  r = runClient({"--server", d.address(), "scene", "list"});
  EXPECT_NE(r.out.find("(0 added)"), std::string::npos) << r.out;

  fs::create_directories(t.path / "bad");
  std::ofstream(t.path / "bad" / "scene.json") << R"({"format": "smokevis-scene/1", "colour": 1})";
  r = runClient({"--server", d.address(), "scene", "load", (t.path / "bad" / "scene.json").string(), "--id", "bad"});
  EXPECT_EQ(r.rc, 2) << r.out;
  // The error names the uploaded file and the field, not the daemon's copy of it.
  EXPECT_NE(r.err.find("scene.json: /colour: unknown top-level section"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("<input>"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find(d.dataDir().string()), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d.dataDir() / "scenes" / "bad"));
  EXPECT_EQ(d.terminate(), 0);
}
