// smokevisd end to end, with a real daemon on 127.0.0.1 and the real client: results identical to
// the in-process run, nothing lost over kill -9, cancel, deadlines, concurrency, bad input, auth.
// Tiny images (16-48 px, 1-16 spp) keep it fast.
#include <future>
#include <set>

#include <grpcpp/generic/generic_stub.h>
#include <nlohmann/json.hpp>

#include "core/digest.h"
#include "core/film.h"
#include "tests/integration/daemon_harness.h"

using namespace smokevis::test;
namespace v1 = smokevis::v1;

namespace {

// Polls (no clock) until pred(status) holds or the job is terminal; returns the last status.
template <typename Pred>
v1::JobStatus pollJob(const std::shared_ptr<grpc::Channel>& ch, const std::string& id, Pred pred) {
  v1::JobStatus s;
  for (int i = 0; i < 200000; ++i) {
    s = getJob(ch, id);
    if (pred(s) || s.state() == v1::JOB_STATE_SUCCEEDED || s.state() == v1::JOB_STATE_FAILED ||
        s.state() == v1::JOB_STATE_CANCELLED)
      return s;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return s;
}

std::string submitNoWait(const Daemon& d, const fs::path& study) {
  const ProcResult r = runClient({"--server", d.address(), "study", "submit", study.string()});
  EXPECT_EQ(r.rc, 0) << r.err;
  return lastLine(r.out);
}

}  // namespace

TEST(Daemon, EndToEndStreamedFramesIdenticalToInProcess) {
  TempDir t("e2e");
  Daemon d(t.path / "data");
  d.start();
  const fs::path study = writeStudy(t.path / "s", 3, 16, 2);
  // load explicitly, then submit (the daemon already holds it: nothing is uploaded again)
  ProcResult r = runClient({"--server", d.address(), "scene", "load",
                            (fs::path(sourceDir()) / "scenes/cornell-box/scene.json").string(), "--id", "cornell-box"});
  ASSERT_EQ(r.rc, 0) << r.err;
  r = runClient({"--server", d.address(), "scene", "list"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("cornell-box"), std::string::npos);
  r = runClient({"--server", d.address(), "study", "submit", study.string(), "--wait", "--out", (t.path / "remote").string()});
  ASSERT_EQ(r.rc, 0) << r.err << d.log();
  EXPECT_NE(r.err.find("already held"), std::string::npos) << r.err;
  r = runClient({"study", study.string(), "--out", (t.path / "local").string(), "--quiet"});
  ASSERT_EQ(r.rc, 0) << r.err;
  // `smokevis --server ADDR study STUDY.json` without --out writes to out/<study name>, as in-process.
  fs::create_directories(t.path / "cwd");
  r = runProgram("smokevis", {"--server", d.address(), "study", study.string()}, {}, t.path / "cwd");
  ASSERT_EQ(r.rc, 0) << r.err << d.log();
  expectSameImages(t.path / "local", t.path / "cwd" / "out" / "it");

  const auto remote = sortedFiles(t.path / "remote"), local = sortedFiles(t.path / "local");
  EXPECT_EQ(remote, local);
  EXPECT_EQ(remote.size(), 3u * 3u + 1u);  // exr, luminance exr, png per frame + study_stats.json
  EXPECT_EQ(remote.front(), "frame_0000_t000.000.exr");
  expectSameImages(t.path / "local", t.path / "remote");
  for (const auto& name : remote) {  // the daemon's files are byte-identical to the in-process ones
    if (name != "study_stats.json") {
      EXPECT_EQ(smokevis::sha256File((t.path / "remote" / name).string()),
                smokevis::sha256File((t.path / "local" / name).string()))
          << name;
    }
  }
  const auto stats = nlohmann::json::parse(readFileText(t.path / "remote" / "study_stats.json"));
  EXPECT_EQ(stats["frames_done"], 3);
  EXPECT_EQ(stats["frames"].size(), 3u);
  EXPECT_TRUE(stats.contains("wall_seconds"));

  // A watch on the finished job replays its frames.
  r = runClient({"--server", d.address(), "job", "list"});
  ASSERT_EQ(r.rc, 0) << r.err;
  const std::string id = r.out.substr(0, r.out.find('\t'));
  r = runClient({"--server", d.address(), "job", "watch", id, "--out", (t.path / "replay").string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(sortedFiles(t.path / "replay"), remote);
  expectSameImages(t.path / "local", t.path / "replay");
  EXPECT_EQ(d.terminate(), 0);
}

TEST(Daemon, KillDashNineMidJobResumesWithoutLosingOrDuplicatingFrames) {
  TempDir t("kill");
  Daemon d(t.path / "data");
  d.start();
  const int frames = 24;
  const fs::path study = writeStudy(t.path / "s", frames, 48, 24, R"(, "outputs": {"png": false, "luminance": false})");
  const std::string id = submitNoWait(d, study);
  ASSERT_EQ(id.rfind("j-", 0), 0u) << id;
  const v1::JobStatus mid = pollJob(d.channel(), id, [](const v1::JobStatus& s) { return s.frames_done() >= 2; });
  d.kill9();
  ASSERT_EQ(mid.state(), v1::JOB_STATE_RUNNING) << "the job finished before it could be killed; make it longer";
  const uint32_t done_before = mid.frames_done();
  d.start();  // same data dir: the journal says the job was running
  auto ch = d.channel();
  auto stub = v1::JobService::NewStub(ch);
  grpc::ClientContext ctx;
  v1::WatchJobRequest req;
  req.set_job_id(id);
  req.set_frames(true);
  auto reader = stub->WatchJob(&ctx, req);
  v1::JobEvent ev;
  std::map<uint32_t, int> seen;
  v1::JobStatus last;
  while (reader->Read(&ev)) {
    if (ev.has_frame()) seen[ev.frame().index()]++;
    if (ev.has_status()) last = ev.status();
  }
  ASSERT_TRUE(reader->Finish().ok());
  EXPECT_EQ(last.state(), v1::JOB_STATE_SUCCEEDED) << last.error() << d.log();
  EXPECT_EQ(last.attempts(), 2u);
  EXPECT_EQ(last.frames_done(), uint32_t(frames));
  ASSERT_EQ(seen.size(), size_t(frames));
  for (const auto& [i, n] : seen) EXPECT_EQ(n, 1) << "frame " << i;
  const auto stats = nlohmann::json::parse(last.stats_json());
  EXPECT_LE(stats["frames_rendered_this_run"].get<int>(), frames - int(done_before))
      << "frames finished before the kill were rendered again";
  // study_stats.json, as the daemon keeps it and as the client receives it, says so too.
  const auto file_stats = nlohmann::json::parse(readFileText(d.dataDir() / "jobs" / id / "study_stats.json"));
  EXPECT_EQ(file_stats.value("attempts", 0), 2) << file_stats.dump();
  // The daemon's result directory holds each frame once, nothing half-written.
  int exr = 0;
  for (const auto& e : fs::directory_iterator(d.dataDir() / "jobs" / id)) {
    const std::string n = e.path().filename().string();
    EXPECT_EQ(n.find(".part"), std::string::npos) << n;
    exr += n.size() > 4 && n.substr(n.size() - 4) == ".exr";
  }
  EXPECT_EQ(exr, frames);
  // The same frames as an uninterrupted in-process run.
  ProcResult r = runClient({"study", study.string(), "--out", (t.path / "local").string(), "--quiet"});
  ASSERT_EQ(r.rc, 0) << r.err;
  expectSameImages(t.path / "local", d.dataDir() / "jobs" / id);
}

TEST(Daemon, CancelAndDeadlineKeepTheDaemonServing) {
  TempDir t("cancel");
  Daemon d(t.path / "data");
  d.start();
  const fs::path longer = writeStudy(t.path / "long", 400, 40, 16, R"(, "outputs": {"png": false, "luminance": false})");
  const std::string id = submitNoWait(d, longer);
  pollJob(d.channel(), id, [](const v1::JobStatus& s) { return s.state() == v1::JOB_STATE_RUNNING; });
  {  // a watch with a short deadline ends with DEADLINE_EXCEEDED; the job goes on
    auto stub = v1::JobService::NewStub(d.channel());
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(300));
    v1::WatchJobRequest req;
    req.set_job_id(id);
    req.set_frames(true);
    auto reader = stub->WatchJob(&ctx, req);
    v1::JobEvent ev;
    while (reader->Read(&ev)) {
    }
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  }
  EXPECT_NE(getJob(d.channel(), id).state(), v1::JOB_STATE_CANCELLED);
  ProcResult r = runClient({"--server", d.address(), "job", "cancel", id});
  ASSERT_EQ(r.rc, 0) << r.err;
  const v1::JobStatus s = pollJob(d.channel(), id, [](const v1::JobStatus&) { return false; });
  EXPECT_EQ(s.state(), v1::JOB_STATE_CANCELLED);
  EXPECT_LT(s.frames_done(), 400u);
  r = runClient({"--server", d.address(), "job", "watch", id, "--out", (t.path / "w").string()});
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.err.find("cancelled"), std::string::npos) << r.err;
  // Still serving: a small study succeeds.
  const fs::path small = writeStudy(t.path / "small", 1, 16, 1);
  r = runClient({"--server", d.address(), "study", "submit", small.string(), "--wait", "--out", (t.path / "o").string()});
  EXPECT_EQ(r.rc, 0) << r.err;
  // Cancelling a queued job: behind a long one with one worker.
  const std::string a = submitNoWait(d, longer), b = submitNoWait(d, small);
  r = runClient({"--server", d.address(), "job", "cancel", b});
  EXPECT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(getJob(d.channel(), b).state(), v1::JOB_STATE_CANCELLED);
  runClient({"--server", d.address(), "job", "cancel", a});
  EXPECT_EQ(d.terminate(), 0);
}

TEST(Daemon, EightConcurrentClients) {
  TempDir t("eight");
  Daemon d(t.path / "data", {"--max-concurrent-jobs", "2"});
  d.start();
  const fs::path study = writeStudy(t.path / "s", 2, 16, 1);
  std::vector<std::future<ProcResult>> clients;
  for (int i = 0; i < 8; ++i)
    clients.push_back(std::async(std::launch::async, [&, i] {
      return runClient({"--server", d.address(), "study", "submit", study.string(), "--wait", "--out",
                        (t.path / ("out" + std::to_string(i))).string()});
    }));
  std::vector<ProcResult> results;
  for (auto& c : clients) results.push_back(c.get());
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(results[i].rc, 0) << i << ": " << results[i].err;
    EXPECT_EQ(sortedFiles(t.path / ("out" + std::to_string(i))).size(), 7u) << i;
  }
  for (int i = 1; i < 8; ++i) expectSameImages(t.path / "out0", t.path / ("out" + std::to_string(i)));
  ProcResult r = runClient({"--server", d.address(), "scene", "list"});
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << "one scene, uploaded once:\n" << r.out;
}

TEST(Daemon, BadInputGetsClearErrorsAndNeverReplacesWhatIsHeld) {
  TempDir t("bad");
  Daemon d(t.path / "data", {"--scene-root", (fs::path(sourceDir()) / "scenes").string(), "--config",
                             (t.path / "config.json").string()});
  std::ofstream(t.path / "config.json") << R"({"limits": {"max_scene_bytes": 1000000}})";
  d.start();
  const std::string cornell = (fs::path(sourceDir()) / "scenes/cornell-box/scene.json").string();
  ProcResult r = runClient({"--server", d.address(), "scene", "load", cornell, "--id", "box"});
  ASSERT_EQ(r.rc, 0) << r.err;
  r = runClient({"--server", d.address(), "scene", "list"});
  const std::string listed = r.out;

  // A malformed scene under the same id: refused, the good one stays.
  fs::create_directories(t.path / "bad");
  std::ofstream(t.path / "bad" / "scene.json") << R"({"format": "smokevis-scene/1", "objects": 5})";
  r = runClient({"--server", d.address(), "scene", "load", (t.path / "bad" / "scene.json").string(), "--id", "box"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("INVALID_ARGUMENT"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/objects"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find(d.dataDir().string()), std::string::npos) << "message leaks the daemon's paths: " << r.err;
  r = runClient({"--server", d.address(), "scene", "list"});
  EXPECT_EQ(r.out, listed);

  auto scenes = v1::SceneService::NewStub(d.channel());
  auto upload = [&](const std::vector<v1::SceneUploadMessage>& msgs, v1::SceneInfo* info) {
    grpc::ClientContext ctx;
    auto w = scenes->UploadScene(&ctx, info);
    for (const auto& m : msgs)
      if (!w->Write(m)) break;
    w->WritesDone();
    return w->Finish();
  };
  auto begin = [](uint64_t total, const std::string& id = "x") {
    v1::SceneUploadMessage m;
    m.mutable_begin()->set_scene_id(id);
    m.mutable_begin()->set_scene_file("scene.json");
    m.mutable_begin()->set_total_bytes(total);
    m.mutable_begin()->set_file_count(1);
    return m;
  };
  auto header = [](const std::string& path, uint64_t size, const std::string& sha) {
    v1::SceneUploadMessage m;
    m.mutable_file()->set_path(path);
    m.mutable_file()->set_size(size);
    m.mutable_file()->set_sha256(sha);
    return m;
  };
  auto chunk = [](const std::string& data, uint64_t off = 0) {
    v1::SceneUploadMessage m;
    m.mutable_chunk()->set_offset(off);
    m.mutable_chunk()->set_data(data);
    return m;
  };
  v1::SceneUploadMessage end;
  end.mutable_end();
  v1::SceneInfo info;
  // Oversized upload.
  grpc::Status st = upload({begin(uint64_t(1) << 40)}, &info);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << st.error_message();
  // Truncated chunk stream: 1000 bytes announced, 10 sent, stream closed.
  st = upload({begin(1000), header("scene.json", 1000, std::string(64, 'a')), chunk("0123456789")}, &info);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("truncated"), std::string::npos) << st.error_message();
  // A chunk at the wrong offset (a lost chunk).
  st = upload({begin(20), header("scene.json", 20, std::string(64, 'a')), chunk("0123456789", 10)}, &info);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
  // Path traversal in the upload and in the scene's references.
  st = upload({begin(2), header("../evil.json", 2, smokevis::sha256Hex("{}"))}, &info);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
  const std::string sneaky = R"({"format": "smokevis-scene/1", "spectra": {"w": {"csv": "/etc/hostname"}}})";
  st = upload({begin(sneaky.size()), header("scene.json", sneaky.size(), smokevis::sha256Hex(sneaky)), chunk(sneaky), end},
              &info);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
  {
    v1::LoadScenePathRequest req;
    req.set_path("../CMakeLists.txt");
    grpc::ClientContext ctx;
    EXPECT_EQ(scenes->LoadScenePath(&ctx, req, &info).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    req.set_path("cornell-box/scene.json");
    req.set_scene_id("from-root");
    grpc::ClientContext ctx2;
    EXPECT_TRUE(scenes->LoadScenePath(&ctx2, req, &info).ok());
    EXPECT_GT(info.triangles(), 0u);
  }

  auto jobs = v1::JobService::NewStub(d.channel());
  auto submit = [&](const std::string& json) {
    grpc::ClientContext ctx;
    v1::SubmitStudyRequest req;
    req.set_study_json(json);
    v1::SubmitStudyResponse resp;
    return jobs->SubmitStudy(&ctx, req, &resp);
  };
  // NaN in a study.
  st = submit(R"({"format": "smokevis-study/1", "scene": {"id": "box"}, "times": [0, NaN]})");
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("NaN"), std::string::npos) << st.error_message();
  fs::create_directories(t.path / "nan");
  std::ofstream(t.path / "nan" / "study.json") << R"({"format": "smokevis-study/1", "scene": {"id": "box"}, "times": [NaN]})";
  r = runClient({"--server", d.address(), "study", "submit", (t.path / "nan" / "study.json").string()});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("study.json"), std::string::npos) << r.err;
  // Unknown scene, too many pixels, too many spp.
  EXPECT_EQ(submit(R"({"format": "smokevis-study/1", "scene": {"id": "nope"}, "times": [0]})").error_code(),
            grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(submit(R"({"format": "smokevis-study/1", "scene": {"id": "box"}, "times": [0], "resolution": [8192, 8192]})")
                .error_code(),
            grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(submit(R"({"format": "smokevis-study/1", "scene": {"id": "box"}, "times": [0], "spp": 100000000})")
                .error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(submit("[1, 2").error_code(), grpc::StatusCode::INVALID_ARGUMENT);

  // Still alive and serving the good scene.
  ASSERT_TRUE(d.alive());
  r = runClient({"--server", d.address(), "scene", "list"});
  EXPECT_NE(r.out.find("box"), std::string::npos);
  fs::create_directories(t.path / "ok");
  std::ofstream(t.path / "ok" / "study.json")
      << R"({"format": "smokevis-study/1", "scene": {"id": "box"}, "times": [0], "resolution": [16, 16], "spp": 1})";
  r = runClient({"--server", d.address(), "study", "submit", (t.path / "ok" / "study.json").string(), "--wait", "--out",
                 (t.path / "ok" / "out").string()});
  EXPECT_EQ(r.rc, 0) << r.err;
}

TEST(Daemon, TokenRequiredWhenConfigured) {
  TempDir t("auth");
  Daemon d(t.path / "data", {}, {{"SMOKEVIS_TOKEN", "s3cret-token"}});
  d.start();
  ProcResult r = runClient({"--server", d.address(), "scene", "list"}, {{"SMOKEVIS_TOKEN", ""}});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("UNAUTHENTICATED"), std::string::npos) << r.err;
  r = runClient({"--server", d.address(), "job", "list"}, {{"SMOKEVIS_TOKEN", "wrong"}});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("UNAUTHENTICATED"), std::string::npos) << r.err;
  std::ofstream(t.path / "token") << "s3cret-token\n";
  r = runClient({"--server", d.address(), "--token-file", (t.path / "token").string(), "scene", "list"},
                {{"SMOKEVIS_TOKEN", ""}});
  EXPECT_EQ(r.rc, 0) << r.err;
  r = runClient({"--server", d.address(), "job", "list"}, {{"SMOKEVIS_TOKEN", "s3cret-token"}});
  EXPECT_EQ(r.rc, 0) << r.err;
  // Non-loopback binds are refused without TLS.
  const ProcResult bad = runProgram("smokevisd", {"--listen", "0.0.0.0:0", "--data-dir", (t.path / "d2").string()});
  EXPECT_EQ(bad.rc, 2);
  EXPECT_NE(bad.err.find("TLS"), std::string::npos) << bad.err;
}

TEST(Daemon, HealthServiceAndCacheSnapshots) {
  TempDir t("health");
  Daemon d(t.path / "data");
  d.start();
  {  // grpc.health.v1.Health/Check with an empty request: status SERVING (field 1 = 1)
    grpc::GenericStub stub(d.channel());
    grpc::ClientContext ctx;
    grpc::Slice empty("", 0);
    grpc::ByteBuffer req(&empty, 1), resp;  // an empty HealthCheckRequest (service "")
    std::promise<grpc::Status> done;
    stub.UnaryCall(&ctx, "/grpc.health.v1.Health/Check", grpc::StubOptions(), &req, &resp,
                   [&](grpc::Status s) { done.set_value(s); });
    ASSERT_TRUE(done.get_future().get().ok());
    std::vector<grpc::Slice> slices;
    ASSERT_TRUE(resp.Dump(&slices).ok());
    std::string bytes;
    for (const auto& s : slices) bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
    EXPECT_EQ(bytes, std::string("\x08\x01", 2));
  }
  ProcResult r = runClient({"--server", d.address(), "scene", "load",
                            (fs::path(sourceDir()) / "scenes/cornell-box/scene.json").string(), "--id", "box"});
  ASSERT_EQ(r.rc, 0) << r.err;
  r = runClient({"--server", d.address(), "cache", "stats"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("box: "), std::string::npos) << r.out;
  // No hit or miss counts: the caches do not count lookups (GetCacheStats fields 5-6 are reserved).
  EXPECT_EQ(r.out.find("hits"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("misses"), std::string::npos) << r.out;
  r = runClient({"--server", d.address(), "cache", "snapshot", "box", "--name", "s1"});
  ASSERT_EQ(r.rc, 0) << r.err;
  r = runClient({"--server", d.address(), "cache", "restore", "box", "s1"});
  EXPECT_EQ(r.rc, 0) << r.err;
  // A corrupt snapshot is refused and the held cache left alone.
  const fs::path snap = d.dataDir() / "snapshots" / "box" / "s1.svcache";
  std::string bytes = readFileText(snap);
  bytes[bytes.size() / 2] ^= 0x55;
  std::ofstream(snap, std::ios::binary | std::ios::trunc) << bytes;
  r = runClient({"--server", d.address(), "cache", "restore", "box", "s1"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("checksum"), std::string::npos) << r.err;
  r = runClient({"--server", d.address(), "cache", "restore", "box", "missing"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("NOT_FOUND"), std::string::npos) << r.err;
  EXPECT_TRUE(d.alive());
}
