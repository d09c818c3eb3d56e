// The remote subcommands: talk to smokevisd (docs/api.md). Global options go before the
// subcommand (`smokevis --server HOST:PORT scene list`) or after it.
//   scene load SCENE.json [--id ID] | scene load --server-path REL [--id ID] | scene list | scene unload ID
//   keyframe add SCENE_ID FILE.vdb --time T [--medium M] [--grid G] | keyframe add ... --server-path REL
//   keyframe add SCENE_ID --fds CASE.smv [--source plot3d|smoke3d] [--transform SPEC] [--times T,...]
//   study submit STUDY.json [--wait --out DIR] [--priority P] [--method M] [--scene-id ID]
//   job watch ID --out DIR | job cancel ID | job list [--all] | job status ID
//   cache stats [SCENE_ID] | cache snapshot SCENE_ID [--name N] | cache restore SCENE_ID NAME
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>

#include <nlohmann/json.hpp>

#include "client/commands.h"
#include "client/fds_convert.h"
#include "client/progress_line.h"
#include "client/remote.h"
#include "core/digest.h"
#include "core/error.h"
#include "study/study.h"

namespace smokevis::client {
namespace fs = std::filesystem;

std::string submitStudy(Remote& r, const std::string& study_path, const std::string& scene_id_opt, int priority,
                        const std::string& method, bool print_progress);

namespace {

std::string token_file;

Remote connect() {
  RemoteOptions& o = remoteOptions();
  if (o.server.empty())
    if (const char* s = std::getenv("SMOKEVIS_SERVER")) o.server = s;
  if (o.token.empty()) {
    if (!token_file.empty()) {
      std::ifstream in(token_file);
      if (!in) throw InputError(token_file, "--token-file", "cannot read the token file");
      std::getline(in, o.token);
    } else if (const char* t = std::getenv("SMOKEVIS_TOKEN")) {
      o.token = t;
    }
    while (!o.token.empty() && (o.token.back() == '\r' || o.token.back() == ' ')) o.token.pop_back();
  }
  return Remote(o);
}

void printStatus(const v1::JobStatus& s) {
  std::cout << "job " << s.job_id() << ": " << stateName(s.state()) << ", " << s.frames_done() << "/"
            << s.frames_total() << " frames, " << std::fixed << std::setprecision(1) << 100 * s.progress() << "%";
  if (s.state() == v1::JOB_STATE_RUNNING && s.eta_seconds() >= 0) std::cout << ", ETA " << formatDuration(s.eta_seconds());
  std::cout << "\n  scene " << s.scene_id() << ", study " << s.study_name() << ", method " << s.method()
            << ", priority " << s.priority() << ", attempts " << s.attempts() << "\n  submitted " << s.submitted_at();
  if (!s.started_at().empty()) std::cout << ", started " << s.started_at();
  if (!s.finished_at().empty()) std::cout << ", finished " << s.finished_at();
  std::cout << "\n";
  if (!s.error().empty()) std::cout << "  error: " << s.error() << "\n";
}

void finishWatch(const v1::JobStatus& s, const std::string& out) {
  if (s.state() == v1::JOB_STATE_SUCCEEDED) {
    if (!out.empty()) std::cout << "job " << s.job_id() << " succeeded; results in " << out << "\n";
    return;
  }
  if (s.state() == v1::JOB_STATE_FAILED) throw std::runtime_error("job " + s.job_id() + " failed: " + s.error());
  if (s.state() == v1::JOB_STATE_CANCELLED) throw std::runtime_error("job " + s.job_id() + " was cancelled");
  throw std::runtime_error("job " + s.job_id() + " is " + stateName(s.state()));
}

// One AddKeyframe call: the .vdb at `path` uploaded (or `server_path` on the daemon) at time t.
v1::KeyframeInfo addKeyframe(Remote& r, const std::string& scene_id, const std::string& path,
                             const std::string& server_path, double time, const std::string& medium,
                             const std::string& grid) {
  auto ctx = r.context(std::max(r.options().timeout, 600.0));
  v1::KeyframeInfo info;
  auto w = r.scenes().AddKeyframe(ctx.get(), &info);
  v1::KeyframeUploadMessage m;
  auto* b = m.mutable_begin();
  b->set_scene_id(scene_id);
  b->set_time(time);
  b->set_medium(medium);
  b->set_grid(grid);
  b->set_server_path(server_path);
  bool ok = true;
  if (server_path.empty()) {
    if (path.empty()) throw UsageError("keyframe add: give VDB or --server-path REL");
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) throw InputError(path, "", "keyframe file not found (or not a regular file)");
    const uint64_t size = fs::file_size(path);
    b->set_total_bytes(size);
    ok = w->Write(m);
    v1::KeyframeUploadMessage h;
    h.mutable_file()->set_path(fs::path(path).filename().string());
    h.mutable_file()->set_size(size);
    h.mutable_file()->set_sha256(sha256File(path));
    ok = ok && w->Write(h);
    std::ifstream in(path, std::ios::binary);
    std::string buf(256 << 10, '\0');
    uint64_t off = 0;
    while (ok && off < size) {
      in.read(buf.data(), std::streamsize(buf.size()));
      const size_t n = size_t(in.gcount());
      if (n == 0) break;
      v1::KeyframeUploadMessage c;
      c.mutable_chunk()->set_offset(off);
      c.mutable_chunk()->set_data(buf.data(), n);
      ok = w->Write(c);
      off += n;
    }
  } else {
    ok = w->Write(m);
  }
  if (ok) {
    v1::KeyframeUploadMessage e;
    e.mutable_end();
    w->Write(e);
  }
  w->WritesDone();
  check(w->Finish(), "add keyframe " + (server_path.empty() ? path : server_path));
  return info;
}

// `keyframe add SCENE --fds CASE.smv`: every dump of the case (core/fds_vdb.h, as `fds2vdb` writes
// it) sent as a keyframe at its FDS time, grid "extinction", in time order. The .vdb files live in a
// temporary directory for the duration of the uploads.
void addFdsKeyframes(Remote& r, const std::string& scene_id, const std::string& medium, const FdsConvertOptions& o) {
  const fs::path tmp = fs::temp_directory_path() / ("smokevis_fds_keyframes_" + std::to_string(::getpid()));
  fs::remove_all(tmp);
  struct Cleanup {
    fs::path p;
    ~Cleanup() {
      std::error_code ec;
      fs::remove_all(p, ec);
    }
  } cleanup{tmp};
  const auto written = convertFdsCase(o, tmp.string());
  uint64_t bytes = 0;
  for (const auto& k : written) {
    const v1::KeyframeInfo info = addKeyframe(r, scene_id, (tmp / k.file).string(), "", k.time, medium, "extinction");
    bytes += info.bytes();
    std::cout << "keyframe t=" << info.time() << " s added to scene " << scene_id << " (" << k.file << ", "
              << info.bytes() << " bytes, max K " << k.max_extinction << " 1/m)\n";
  }
  std::cout << written.size() << " FDS keyframes (" << o.source << ") added to scene " << scene_id << ", " << bytes
            << " bytes\n";
}

FdsConvertOptions fds_opts;

struct Args {
  std::string path, id, server_path, medium, grid, out, method, name, job;
  double time = 0;  // keyframe add --time (required there: its CLI::Option says whether it was given)
  int priority = 0;
  bool wait = false, all = false;
  double watch_timeout = 0;
} a;

void addRemoteFlags(CLI::App* c) { c->fallthrough(); }

const CommandRegistration reg(310, [](CLI::App& app) {
  RemoteOptions& o = remoteOptions();
  app.add_option("--server", o.server, "smokevisd address HOST:PORT or unix:PATH (env SMOKEVIS_SERVER)");
  app.add_option("--token-file", token_file, "file with the daemon's bearer token (env SMOKEVIS_TOKEN)");
  app.add_flag("--tls", o.tls, "connect with TLS (system CA roots unless --tls-ca)");
  app.add_option("--tls-ca", o.tls_ca, "PEM CA certificate that signed the daemon's certificate (implies --tls)");
  app.add_option("--timeout", o.timeout, "seconds allowed for each call (default 60)");

  // scene
  auto* scene = app.add_subcommand("scene", "Scenes held by the daemon");
  scene->require_subcommand(1);
  auto* load = scene->add_subcommand("load", "Upload a scene JSON and its files, or load a path on the server");
  load->add_option("SCENE", a.path, "scene JSON to upload");
  load->add_option("--id", a.id, "id to hold it under (default: the scene's directory name)");
  load->add_option("--server-path", a.server_path, "load this path, relative to the daemon's scene root, instead");
  addRemoteFlags(load);
  load->callback([] {
    Remote r = connect();
    v1::SceneInfo info;
    if (!a.server_path.empty()) {
      v1::LoadScenePathRequest req;
      req.set_scene_id(a.id);
      req.set_path(a.server_path);
      check(r.scenes().LoadScenePath(r.context().get(), req, &info), "load " + a.server_path);
    } else {
      if (a.path.empty()) throw UsageError("scene load: give SCENE.json or --server-path REL");
      info = r.uploadScene(a.path, a.id.empty() ? defaultSceneId(a.path) : a.id);
    }
    std::cout << "scene " << info.scene_id() << " (" << info.name() << "): " << info.triangles() << " triangles, "
              << info.lights() << " lights, " << info.media() << " media"
              << (info.already_held() ? " — already held, nothing uploaded" : "") << "\n";
  });
  auto* list = scene->add_subcommand("list", "List held scenes");
  addRemoteFlags(list);
  list->callback([] {
    Remote r = connect();
    v1::ListScenesResponse resp;
    check(r.scenes().ListScenes(r.context().get(), {}, &resp), "list scenes");
    for (const auto& s : resp.scenes())
      std::cout << s.scene_id() << "\t" << s.name() << "\t" << s.triangles() << " triangles\t" << s.media_keyframes()
                << " keyframes (" << s.keyframes_size() << " added)\t" << s.source() << "\t" << s.digest().substr(0, 12) << "\n";
    if (resp.scenes().empty()) std::cerr << "(no scenes held)\n";
  });
  auto* unload = scene->add_subcommand("unload", "Drop a held scene and its cache");
  unload->add_option("ID", a.id)->required();
  addRemoteFlags(unload);
  unload->callback([] {
    Remote r = connect();
    v1::UnloadSceneRequest req;
    req.set_scene_id(a.id);
    v1::UnloadSceneResponse resp;
    check(r.scenes().UnloadScene(r.context().get(), req, &resp), "unload " + a.id);
    std::cout << "scene " << a.id << " unloaded\n";
  });

  // keyframe
  auto* kf = app.add_subcommand("keyframe", "Smoke keyframes of a held scene");
  kf->require_subcommand(1);
  auto* add = kf->add_subcommand("add", "Add a .vdb smoke keyframe at a simulation time");
  add->add_option("SCENE_ID", a.id)->required();
  add->add_option("VDB", a.path, "the .vdb file to upload");
  CLI::Option* time_opt = add->add_option("--time", a.time, "simulation time of the keyframe (s); not with --fds");
  add->add_option("--medium", a.medium, "medium name (default: the scene's first)");
  add->add_option("--grid", a.grid, "FloatGrid name in the file (default extinction, see core/media.h)");
  add->add_option("--server-path", a.server_path, "a .vdb path relative to the daemon's scene root instead");
  add->add_option("--fds", fds_opts.smv,
                  "an FDS case (CASE.smv): convert every dump (or those nearest --times) and send each as a keyframe "
                  "at its FDS time (docs/fds-import.md)");
  addFdsConvertOptions(add, fds_opts);
  addRemoteFlags(add);
  add->callback([time_opt] {
    Remote r = connect();
    if (!fds_opts.smv.empty()) {
      if (!a.path.empty() || !a.server_path.empty() || time_opt->count() > 0 || !a.grid.empty())
        throw UsageError("keyframe add --fds: the case gives the files, times and grid; drop VDB, --server-path, --time, --grid");
      addFdsKeyframes(r, a.id, a.medium, fds_opts);
      return;
    }
    if (time_opt->count() == 0) throw UsageError("keyframe add: --time T is required (or use --fds CASE.smv)");
    const v1::KeyframeInfo info = addKeyframe(r, a.id, a.path, a.server_path, a.time, a.medium, a.grid);
    std::cout << "keyframe t=" << info.time() << " s added to scene " << a.id << " (" << info.bytes() << " bytes)\n";
  });

  // study submit (under the in-process `study` command of cmd_study.cpp)
  auto* study = app.get_subcommand("study");
  auto* submit = study->add_subcommand("submit", "Submit a study to the daemon (uploads its scene if needed)");
  submit->add_option("STUDY", a.path, "study JSON")->required();
  submit->add_flag("--wait", a.wait, "watch the job and write its results to --out");
  submit->add_option("--out", a.out, "where to write the results (with --wait)");
  submit->add_option("--priority", a.priority, "higher runs first (-100..100, default 0)");
  submit->add_option("--method", a.method, "override the study's method");
  submit->add_option("--scene-id", a.id, "id of the scene on the daemon (default: the scene's directory name)");
  addRemoteFlags(submit);
  submit->callback([] {
    if (a.wait && a.out.empty()) throw UsageError("study submit --wait needs --out DIR");
    Remote r = connect();
    const std::string id = submitStudy(r, a.path, a.id, a.priority, a.method, !a.wait);
    if (!a.wait) {
      std::cout << id << "\n";  // the job id is the last line
      return;
    }
    std::cerr << "job " << id << " submitted; watching\n";
    finishWatch(r.watch(id, a.out), a.out);
  });

  // job
  auto* job = app.add_subcommand("job", "Jobs on the daemon");
  job->require_subcommand(1);
  auto* watch = job->add_subcommand("watch", "Stream a job's progress and results (replays finished frames)");
  watch->add_option("ID", a.job)->required();
  watch->add_option("--out", a.out, "write the streamed frames here (omit for progress only)");
  watch->add_option("--watch-timeout", a.watch_timeout, "give up after this many seconds (deadline)");
  addRemoteFlags(watch);
  watch->callback([] {
    Remote r = connect();
    finishWatch(r.watch(a.job, a.out, a.watch_timeout), a.out);
  });
  auto* cancel = job->add_subcommand("cancel", "Cancel a queued or running job");
  cancel->add_option("ID", a.job)->required();
  addRemoteFlags(cancel);
  cancel->callback([] {
    Remote r = connect();
    v1::CancelJobRequest req;
    req.set_job_id(a.job);
    v1::JobStatus s;
    check(r.jobs().CancelJob(r.context().get(), req, &s), "cancel " + a.job);
    std::cout << "job " << s.job_id() << ": " << stateName(s.state())
              << (s.state() == v1::JOB_STATE_RUNNING ? " (stopping at the next check)" : "") << "\n";
  });
  auto* jl = job->add_subcommand("list", "List jobs (newest first)");
  jl->add_flag("--active", a.all, "only queued and running jobs");
  addRemoteFlags(jl);
  jl->callback([] {
    Remote r = connect();
    v1::ListJobsRequest req;
    req.set_active_only(a.all);
    v1::ListJobsResponse resp;
    check(r.jobs().ListJobs(r.context().get(), req, &resp), "list jobs");
    for (const auto& s : resp.jobs())
      std::cout << s.job_id() << "\t" << stateName(s.state()) << "\t" << s.frames_done() << "/" << s.frames_total()
                << "\t" << s.scene_id() << "\t" << s.study_name() << "\t" << s.submitted_at() << "\n";
  });
  auto* status = job->add_subcommand("status", "Show one job");
  status->add_option("ID", a.job)->required();
  addRemoteFlags(status);
  status->callback([] {
    Remote r = connect();
    v1::GetJobRequest req;
    req.set_job_id(a.job);
    v1::JobStatus s;
    check(r.jobs().GetJob(r.context().get(), req, &s), "status " + a.job);
    printStatus(s);
  });

  // cache
  auto* cache = app.add_subcommand("cache", "The daemon's per-scene caches");
  cache->require_subcommand(1);
  auto* stats = cache->add_subcommand("stats", "Records by kind and memory");
  stats->add_option("SCENE_ID", a.id);
  addRemoteFlags(stats);
  stats->callback([] {
    Remote r = connect();
    v1::CacheStatsRequest req;
    req.set_scene_id(a.id);
    v1::CacheStatsResponse resp;
    check(r.cache().GetCacheStats(r.context().get(), req, &resp), "cache stats");
    for (const auto& s : resp.scenes()) {
      std::cout << s.scene_id() << ": " << s.records() << " records, " << s.memory_bytes() << " bytes\n";
      for (const auto& [k, n] : s.records_by_kind()) std::cout << "  " << k << ": " << n << "\n";
      std::cout << "  " << s.stats_json() << "\n";
    }
  });
  auto* snap = cache->add_subcommand("snapshot", "Write a scene's cache to the daemon's disk");
  snap->add_option("SCENE_ID", a.id)->required();
  snap->add_option("--name", a.name, "snapshot name (default: a timestamp)");
  addRemoteFlags(snap);
  snap->callback([] {
    Remote r = connect();
    v1::SnapshotRequest req;
    req.set_scene_id(a.id);
    req.set_name(a.name);
    v1::SnapshotResponse resp;
    check(r.cache().SnapshotCache(r.context().get(), req, &resp), "cache snapshot");
    std::cout << "snapshot " << resp.name() << ": " << resp.bytes() << " bytes, sha256 " << resp.sha256() << " ("
              << resp.path() << " on the daemon)\n";
  });
  auto* restore = cache->add_subcommand("restore", "Replace a scene's cache with a snapshot");
  restore->add_option("SCENE_ID", a.id)->required();
  restore->add_option("NAME", a.name)->required();
  addRemoteFlags(restore);
  restore->callback([] {
    Remote r = connect();
    v1::RestoreRequest req;
    req.set_scene_id(a.id);
    req.set_name(a.name);
    v1::RestoreResponse resp;
    check(r.cache().RestoreCache(r.context().get(), req, &resp), "cache restore");
    std::cout << "cache of " << a.id << " restored from " << a.name << ": " << resp.records() << " records\n";
  });
});

}  // namespace

namespace {
// The daemon names the study it is sent "submitted study", and the signs and routes the client
// inlined into it "/visibility/signs_routes/..." of that study. Its refusal names the user's files
// instead: the study file, or the signs-and-routes file at the field inside it.
grpc::Status namingLocalFiles(const grpc::Status& s, const Study& study) {
  const std::string sent = "submitted study: ", inlined = "/visibility/signs_routes";
  std::string msg = s.error_message();
  if (s.ok() || msg.compare(0, sent.size(), sent) != 0) return s;
  const StudyVisibility& v = study.visibility;
  if (v.enabled && !v.signs_routes_inline && msg.compare(sent.size(), inlined.size() + 1, inlined + "/") == 0)
    msg = v.signs_routes_file + ": " + msg.substr(sent.size() + inlined.size());
  else
    msg = study.file + ": " + msg.substr(sent.size());
  return grpc::Status(s.error_code(), msg, s.error_details());
}
}  // namespace

// Validates the study locally, uploads its scene when the daemon does not hold it, submits.
std::string submitStudy(Remote& r, const std::string& study_path, const std::string& scene_id_opt, int priority,
                        const std::string& method, bool print_progress) {
  Study study = loadStudy(study_path);
  const Study as_read = study;
  if (!study.scene.path.empty()) {
    const std::string id = scene_id_opt.empty() ? defaultSceneId(study.scene.path) : scene_id_opt;
    const v1::SceneInfo info = r.uploadScene(study.scene.path, id);
    std::cerr << "scene " << info.scene_id() << (info.already_held() ? " already held by the daemon" : " uploaded")
              << "\n";
    study.scene = SceneRef{"", info.scene_id()};
  } else if (!scene_id_opt.empty()) {
    study.scene.id = scene_id_opt;
  }
  v1::SubmitStudyRequest req;
  req.set_study_json(studyToJson(study).dump());
  req.set_priority(priority);
  req.set_method(method);
  req.set_client_name("smokevis");
  v1::SubmitStudyResponse resp;
  check(namingLocalFiles(r.jobs().SubmitStudy(r.context().get(), req, &resp), as_read), "submit " + study_path);
  if (print_progress)
    std::cerr << "submitted study " << study.name << " (" << resp.frames() << " frames) as job " << resp.job_id()
              << "\n";
  return resp.job_id();
}

// `smokevis --server X study STUDY.json --out DIR` (no `submit`): submit and wait.
void runStudyRemote(const std::string& study_path, const std::string& out, const std::string& method) {
  Remote r = connect();
  const std::string id = submitStudy(r, study_path, "", 0, method, true);
  finishWatch(r.watch(id, out), out);
}

bool remoteRequested() {
  return !remoteOptions().server.empty() || std::getenv("SMOKEVIS_SERVER") != nullptr;
}

}  // namespace smokevis::client
