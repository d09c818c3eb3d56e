#include "server/services.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <shared_mutex>

#include <spdlog/spdlog.h>

#include "cache/snapshot.h"
#include "core/digest.h"
#include "core/error.h"
#include "core/input_check.h"
#include "core/media.h"
#include "server/keyframes.h"
#include "server/util.h"
#include "study/scene_assets.h"

namespace smokevis::server {
namespace fs = std::filesystem;
using nlohmann::json;

void checkToken(const grpc::ServerContext* ctx, const std::string& token) {
  if (token.empty()) return;
  const auto& md = ctx->client_metadata();
  auto it = md.find("authorization");
  const std::string want = "Bearer " + token;
  if (it == md.end()) throw AuthError("this daemon requires a bearer token (authorization: Bearer ...)");
  const std::string got(it->second.data(), it->second.size());
  // Constant-time comparison: no early exit on the first differing byte.
  unsigned diff = unsigned(got.size() ^ want.size());
  for (size_t i = 0; i < want.size(); ++i) diff |= unsigned(uint8_t(want[i]) ^ uint8_t(i < got.size() ? got[i] : 0));
  if (diff != 0) throw AuthError("invalid bearer token");
}

namespace {

std::shared_ptr<spdlog::logger> slog() { return spdlog::get("scenes"); }

// Removes a staging directory unless it was committed.
struct DirGuard {
  std::string dir;
  bool keep = false;
  ~DirGuard() {
    std::error_code ec;
    if (!keep && !dir.empty()) fs::remove_all(dir, ec);
  }
};

// Receives FileHeader/FileChunk sequences into a staging directory, checking paths, sizes,
// offsets and checksums, and the byte budget.
class UploadReceiver {
 public:
  UploadReceiver(std::string dir, uint64_t max_total, uint32_t max_files, const char* what)
      : dir_(std::move(dir)), max_total_(max_total), max_files_(max_files), what_(what) {}

  void header(const v1::FileHeader& h) {
    closeCurrent();
    if (!isSafeRelativePath(h.path()))
      throw InputError(h.path(), "FileHeader.path", "must be a relative path without '..' (and not absolute)");
    // File systems refuse names over 255 bytes ("File name too long"): say so as the client's error.
    if (h.path().size() > 1024) throw InputError("", "FileHeader.path", "longer than 1024 bytes");
    for (const fs::path& part : fs::path(h.path()))
      if (part.native().size() > 255)
        throw InputError(h.path().substr(0, 80) + "...", "FileHeader.path", "a file or folder name longer than 255 bytes");
    if (files_.count(h.path())) throw InputError(h.path(), "FileHeader.path", "sent twice in one upload");
    if (files_.size() >= max_files_)
      throw LimitError(std::string(what_) + ": more than " + std::to_string(max_files_) + " files");
    if (h.size() > max_total_ || declared_ + h.size() > max_total_)
      throw LimitError(std::string(what_) + " larger than the daemon's limit of " + std::to_string(max_total_) + " bytes");
    if (h.sha256().size() != 64) throw InputError(h.path(), "FileHeader.sha256", "expected 64 hex digits");
    declared_ += h.size();
    const fs::path p = fs::path(dir_) / h.path();
    fs::create_directories(p.parent_path());
    File& f = files_[h.path()];
    f.size = h.size();
    f.sha256 = h.sha256();
    f.out.open(p, std::ios::binary | std::ios::trunc);
    if (!f.out) throw std::runtime_error("cannot create " + p.string());
    current_ = h.path();
  }

  void chunk(const v1::FileChunk& c) {
    const std::string& name = c.path().empty() ? current_ : c.path();
    if (name.empty() || name != current_) throw InputError(name, "FileChunk.path", "chunk for a file that is not open");
    File& f = files_.at(name);
    if (c.offset() != f.written)
      throw InputError(name, "FileChunk.offset", "expected offset " + std::to_string(f.written) + ", got " +
                                                     std::to_string(c.offset()) + " (a chunk was lost or reordered)");
    if (f.written + c.data().size() > f.size)
      throw InputError(name, "FileChunk", "more bytes than the FileHeader declared (" + std::to_string(f.size) + ")");
    f.out.write(c.data().data(), std::streamsize(c.data().size()));
    f.hash.update(c.data().data(), c.data().size());
    f.written += c.data().size();
  }

  // Everything declared arrived and matches its checksum.
  void finish() {
    closeCurrent();
    for (auto& [name, f] : files_) {
      if (f.written != f.size)
        throw InputError(name, "upload", "truncated: received " + std::to_string(f.written) + " of " +
                                             std::to_string(f.size) + " bytes");
      if (f.actual != f.sha256)
        throw InputError(name, "upload", "checksum mismatch (sha256 " + f.actual + ", header said " + f.sha256 + ")");
    }
  }

  std::vector<std::pair<std::string, std::string>> digests() const {
    std::vector<std::pair<std::string, std::string>> v;
    for (const auto& [name, f] : files_) v.emplace_back(name, f.sha256);
    return v;
  }
  uint64_t bytes() const { return declared_; }
  size_t count() const { return files_.size(); }
  bool has(const std::string& p) const { return files_.count(p) > 0; }

 private:
  struct File {
    uint64_t size = 0, written = 0;
    std::string sha256, actual;
    std::ofstream out;
    Sha256 hash;
    bool closed = false;
  };
  void closeCurrent() {
    if (current_.empty()) return;
    File& f = files_.at(current_);
    if (!f.closed) {
      f.out.close();
      if (!f.out) throw std::runtime_error("write failed for " + current_);
      f.actual = f.hash.hexDigest();
      f.closed = true;
    }
    current_.clear();
  }
  std::string dir_;
  uint64_t max_total_;
  uint32_t max_files_;
  const char* what_;
  uint64_t declared_ = 0;
  std::map<std::string, File> files_;
  std::string current_;
};

// A held scene that keyframes were added to (AddKeyframe) is no longer what its file says. An upload
// or load of that file under the same id must neither pass for it (same digest: a study naming the
// file would render the added smoke) nor replace it (another digest: the added keyframes, which the
// journal holds, would be dropped). FAILED_PRECONDITION, saying what to do instead.
void refuseIfKeyframesWereAdded(const HeldScene& h, const std::string& scene_file, bool same_files) {
  size_t added = 0;
  {
    std::shared_lock<std::shared_mutex> lock(h.keyframe_mutex);
    added = h.keyframes.size();
  }
  if (added == 0) return;
  const std::string n = std::to_string(added) + " keyframe" + (added == 1 ? "" : "s");
  if (same_files)
    throw PreconditionError("scene '" + h.id + "' is held with " + n + " added by `keyframe add`, which " +
                            scene_file + " does not list: to render the held smoke name the held scene in the "
                            "study (\"scene\": {\"id\": \"" + h.id + "\"}); to render the file as it is, give it "
                            "another id (--scene-id / --id)");
  throw PreconditionError("scene '" + h.id + "' is held with " + n + " added by `keyframe add`; loading " +
                          scene_file + " under the same id would drop them: give it another id (--scene-id / --id), "
                          "or `scene unload " + h.id + "` first");
}

void fillSceneInfo(const HeldScene& h, v1::SceneInfo* out) {
  out->set_scene_id(h.id);
  out->set_name(h.name);
  out->set_digest(h.digest);
  out->set_triangles(h.scene->mesh.triangles.size());
  out->set_lights(uint32_t(h.scene->lights.size()));
  out->set_media(uint32_t(h.scene->media.size()));
  out->set_bytes(h.bytes);
  out->set_source(h.source);
  out->set_loaded_at(h.loaded_at);
  std::shared_lock<std::shared_mutex> lock(h.keyframe_mutex);  // AddKeyframe changes both below
  uint32_t total = 0;
  for (const auto& m : h.scene->media) total += uint32_t(m->keyframes().size());
  out->set_media_keyframes(total);
  for (const auto& k : h.keyframes) {
    auto* kf = out->add_keyframes();
    kf->set_time(k.time);
    kf->set_file(k.file);
    kf->set_bytes(k.bytes);
    kf->set_medium(k.medium);
  }
}

// `e` with the daemon's copy of a file (`copy`: a path, or a folder prefix) replaced by the file as
// the user named it (`shown`), in the file and in the message.
InputError namingUserFile(const InputError& e, const std::string& copy, const std::string& shown) {
  auto named = [&](std::string t) {
    for (size_t p; (p = t.find(copy)) != std::string::npos;) t.replace(p, copy.size(), shown);
    return t;
  };
  return InputError(named(e.file()), e.field(), named(e.message()));
}

std::string stagingDir(const ServerConfig& c) {
  const fs::path p = fs::path(c.data_dir) / "staging" / randomHex(8);
  fs::create_directories(p);
  return p.string();
}

void fillStatus(const JobView& v, v1::JobStatus* s) {
  s->set_job_id(v.row.id);
  s->set_state(v1::JobState(int(v.row.state)));
  s->set_scene_id(v.row.scene_id);
  s->set_study_name(v.row.study_name);
  s->set_frames_total(uint32_t(v.row.frames_total));
  s->set_frames_done(uint32_t(v.frames.size()));
  s->set_progress(v.progress);
  s->set_eta_seconds(v.eta_seconds);
  s->set_error(v.row.error);
  s->set_priority(v.row.priority);
  s->set_submitted_at(v.row.submitted_at);
  s->set_started_at(v.row.started_at);
  s->set_finished_at(v.row.finished_at);
  s->set_method(v.row.method);
  s->set_attempts(uint32_t(v.row.attempts));
  s->set_stats_json(v.row.stats_json);
}

const char* mediaType(const std::string& name) {
  if (name.size() >= 4 && name.compare(name.size() - 4, 4, ".exr") == 0) return "image/x-exr";
  if (name.size() >= 4 && name.compare(name.size() - 4, 4, ".png") == 0) return "image/png";
  if (name.size() >= 5 && name.compare(name.size() - 5, 5, ".json") == 0) return "application/json";
  return "application/octet-stream";
}

// Streams one file of a job as FileHeader, FileChunk*, FileTrailer. Returns false when the
// client has gone. Throws on a file that no longer matches its journaled checksum.
bool streamFile(grpc::ServerContext* ctx, grpc::ServerWriter<v1::JobEvent>* w, const std::string& dir,
                const FileRow& f, int chunk_bytes) {
  v1::JobEvent ev;
  auto* h = ev.mutable_file();
  h->set_path(f.path);
  h->set_size(f.size);
  h->set_sha256(f.sha256);
  h->set_media_type(mediaType(f.path));
  if (!w->Write(ev)) return false;
  std::ifstream in(fs::path(dir) / f.path, std::ios::binary);
  if (!in) throw std::runtime_error("result file " + f.path + " is missing from the data directory");
  std::string buf(size_t(chunk_bytes), '\0');
  uint64_t off = 0;
  Sha256 hash;
  while (off < f.size) {
    if (ctx->IsCancelled()) return false;
    in.read(buf.data(), std::streamsize(std::min<uint64_t>(buf.size(), f.size - off)));
    const size_t n = size_t(in.gcount());
    if (n == 0) throw std::runtime_error("result file " + f.path + " is shorter than journaled");
    hash.update(buf.data(), n);
    v1::JobEvent c;
    c.mutable_chunk()->set_path(f.path);
    c.mutable_chunk()->set_offset(off);
    c.mutable_chunk()->set_data(buf.data(), n);
    if (!w->Write(c)) return false;
    off += n;
  }
  const std::string actual = hash.hexDigest();
  if (actual != f.sha256) throw std::runtime_error("result file " + f.path + " no longer matches its checksum");
  v1::JobEvent t;
  t.mutable_trailer()->set_path(f.path);
  t.mutable_trailer()->set_size(f.size);
  t.mutable_trailer()->set_sha256(actual);
  return w->Write(t);
}

}  // namespace

// --- scenes -------------------------------------------------------------------------------------

grpc::Status SceneServiceImpl::UploadScene(grpc::ServerContext* ctx, grpc::ServerReader<v1::SceneUploadMessage>* reader,
                                           v1::SceneInfo* resp) {
  return guardedCall("UploadScene", [&]() -> grpc::Status {
    checkToken(ctx, d_.config.token);
    const Limits& L = d_.config.limits;
    v1::SceneUploadMessage m;
    if (!reader->Read(&m) || !m.has_begin())
      throw InputError("", "UploadScene", "the first message must be SceneUploadBegin");
    const v1::SceneUploadBegin begin = m.begin();
    if (!isValidId(begin.scene_id()))
      throw InputError("", "scene_id", "'" + begin.scene_id() + "' is not a valid id ([A-Za-z0-9._-]{1,64})");
    if (!isSafeRelativePath(begin.scene_file()))
      throw InputError(begin.scene_file(), "scene_file", "must be a relative path of one of the uploaded files");
    if (begin.total_bytes() > L.max_scene_bytes)
      throw LimitError("scene upload of " + std::to_string(begin.total_bytes()) + " bytes exceeds the limit of " +
                       std::to_string(L.max_scene_bytes) + " bytes (max_scene_bytes)");
    if (begin.file_count() > L.max_scene_files)
      throw LimitError("scene upload of " + std::to_string(begin.file_count()) + " files exceeds the limit of " +
                       std::to_string(L.max_scene_files) + " (max_scene_files)");
    if (!begin.digest().empty()) {  // the client asks: do you hold exactly this?
      if (auto held = d_.scenes.get(begin.scene_id()); held && held->digest == begin.digest()) {
        refuseIfKeyframesWereAdded(*held, begin.scene_file(), true);
        fillSceneInfo(*held, resp);
        resp->set_already_held(true);
        return grpc::Status::OK;
      }
    }
    DirGuard staging{stagingDir(d_.config)};
    UploadReceiver rx(staging.dir, std::min<uint64_t>(L.max_scene_bytes, begin.total_bytes()), L.max_scene_files,
                      "scene upload");
    bool ended = false;
    while (!ended && reader->Read(&m)) {
      if (ctx->IsCancelled()) return {grpc::StatusCode::CANCELLED, "upload cancelled"};
      if (m.has_file()) rx.header(m.file());
      else if (m.has_chunk()) rx.chunk(m.chunk());
      else if (m.has_end()) ended = true;
      else throw InputError("", "UploadScene", "unexpected message in the upload stream");
    }
    if (!ended)
      throw InputError(begin.scene_file(), "UploadScene",
                       "the upload stream ended before UploadEnd: truncated upload, nothing was changed");
    rx.finish();
    if (rx.count() != begin.file_count())
      throw InputError("", "UploadScene", "received " + std::to_string(rx.count()) + " files, SceneUploadBegin announced " +
                                              std::to_string(begin.file_count()));
    if (!rx.has(begin.scene_file()))
      throw InputError(begin.scene_file(), "scene_file", "is not among the uploaded files");
    const std::string digest = sceneDigest(rx.digests());
    // Commit one upload at a time: concurrent clients uploading the same scene would otherwise race
    // on the final directory (remove + rename). Receiving above stays parallel.
    static std::mutex commit_mutex;
    std::lock_guard<std::mutex> commit_lock(commit_mutex);
    if (auto held = d_.scenes.get(begin.scene_id())) {
      refuseIfKeyframesWereAdded(*held, begin.scene_file(), held->digest == digest);
      if (held->digest == digest) {
        fillSceneInfo(*held, resp);
        resp->set_already_held(true);
        return grpc::Status::OK;
      }
    }
    {  // an uploaded scene may only read its own files
      std::ifstream in(fs::path(staging.dir) / begin.scene_file());
      json j;
      try {
        j = json::parse(in);
      } catch (const json::exception& e) {
        throw InputError(begin.scene_file(), "", std::string("not valid JSON: ") + e.what());
      }
      checkNoPathEscapes(j, begin.scene_file());
    }
    const fs::path final_dir = fs::path(d_.config.data_dir) / "scenes" / begin.scene_id() / digest.substr(0, 16);
    std::error_code ec;
    fs::remove_all(final_dir, ec);
    fs::create_directories(final_dir.parent_path());
    fs::rename(staging.dir, final_dir);
    // A refused install leaves no empty DATA/scenes/<id>/ behind (declared first: runs after
    // `committed` removed the upload's own directory).
    struct RemoveIfEmpty {
      fs::path dir;
      ~RemoveIfEmpty() {
        std::error_code e;
        if (fs::is_empty(dir, e) && !e) fs::remove(dir, e);
      }
    } id_dir{final_dir.parent_path()};
    DirGuard committed{final_dir.string()};
    staging.keep = true;  // moved
    auto old = d_.scenes.get(begin.scene_id());
    std::shared_ptr<HeldScene> h;
    try {
      h = d_.scenes.install(begin.scene_id(), final_dir.string(), begin.scene_file(), "upload", digest, rx.bytes());
    } catch (const InputError& e) {
      // Report the uploaded file name, not the daemon's copy of it.
      throw namingUserFile(e, final_dir.string() + "/", "");
    }
    committed.keep = true;
    if (old && old->dir != h->dir && old->source == "upload") fs::remove_all(old->dir, ec);
    fillSceneInfo(*h, resp);
    return grpc::Status::OK;
  });
}

grpc::Status SceneServiceImpl::LoadScenePath(grpc::ServerContext* ctx, const v1::LoadScenePathRequest* req,
                                             v1::SceneInfo* resp) {
  return guardedCall("LoadScenePath", [&]() -> grpc::Status {
    checkToken(ctx, d_.config.token);
    const std::string path = resolveInsideRoot(d_.config.scene_root, req->path(), "path");
    if (!fs::is_regular_file(path)) throw InputError(req->path(), "path", "is not a scene JSON file");
    std::string id = req->scene_id();
    if (id.empty()) id = fs::path(path).parent_path().filename().string();
    uint64_t bytes = 0;
    std::vector<std::pair<std::string, std::string>> dig;
    for (const auto& f : collectSceneFiles(path)) {
      bytes += f.size;
      dig.emplace_back(f.rel_path, f.sha256);
    }
    if (bytes > d_.config.limits.max_scene_bytes) throw LimitError("scene larger than max_scene_bytes");
    const std::string digest = sceneDigest(dig);
    if (auto held = d_.scenes.get(id)) refuseIfKeyframesWereAdded(*held, req->path(), held->digest == digest);
    auto h = d_.scenes.install(id, fs::path(path).parent_path().string(), fs::path(path).filename().string(),
                               "path:" + req->path(), digest, bytes);
    fillSceneInfo(*h, resp);
    return grpc::Status::OK;
  });
}

grpc::Status SceneServiceImpl::ListScenes(grpc::ServerContext* ctx, const v1::ListScenesRequest*,
                                          v1::ListScenesResponse* resp) {
  return guardedCall("ListScenes", [&]() -> grpc::Status {
    checkToken(ctx, d_.config.token);
    for (const auto& h : d_.scenes.list()) fillSceneInfo(*h, resp->add_scenes());
    return grpc::Status::OK;
  });
}

grpc::Status SceneServiceImpl::UnloadScene(grpc::ServerContext* ctx, const v1::UnloadSceneRequest* req,
                                           v1::UnloadSceneResponse* resp) {
  return guardedCall("UnloadScene", [&]() -> grpc::Status {
    checkToken(ctx, d_.config.token);
    if (!d_.scenes.unload(req->scene_id())) throw NotFoundError("no scene '" + req->scene_id() + "' is held");
    resp->set_unloaded(true);
    return grpc::Status::OK;
  });
}

grpc::Status SceneServiceImpl::AddKeyframe(grpc::ServerContext* ctx, grpc::ServerReader<v1::KeyframeUploadMessage>* reader,
                                           v1::KeyframeInfo* resp) {
  return guardedCall("AddKeyframe", [&]() -> grpc::Status {
    checkToken(ctx, d_.config.token);
    v1::KeyframeUploadMessage m;
    if (!reader->Read(&m) || !m.has_begin())
      throw InputError("", "AddKeyframe", "the first message must be KeyframeBegin");
    const v1::KeyframeBegin begin = m.begin();
    auto held = d_.scenes.get(begin.scene_id());
    if (!held) throw NotFoundError("no scene '" + begin.scene_id() + "' is held");
    if (!std::isfinite(begin.time()) || begin.time() < 0 || begin.time() > kMaxKeyframeTime) {
      char got[32];
      std::snprintf(got, sizeof got, "%g", begin.time());
      throw InputError("", "KeyframeBegin.time", std::string("expected a simulation time in [0, 1e9] s, got ") + got);
    }
    KeyframeRow row;
    row.scene_id = begin.scene_id();
    // The medium's real name ("" = the scene's first): the journal and SceneInfo say which medium it is.
    Medium& medium = keyframeMedium(*held, begin.medium());
    row.medium = medium.name();
    row.grid = begin.grid().empty() ? "extinction" : begin.grid();
    row.time = begin.time();
    std::string source_path, shown;  // shown: the file as the user named it, for messages
    DirGuard staging;
    if (!begin.server_path().empty()) {
      source_path = resolveInsideRoot(d_.config.scene_root, begin.server_path(), "server_path");
      shown = begin.server_path();
      row.bytes = fs::file_size(source_path);
      if (row.bytes > d_.config.limits.max_keyframe_bytes) throw LimitError("keyframe larger than max_keyframe_bytes");
    } else {
      if (begin.total_bytes() > d_.config.limits.max_keyframe_bytes)
        throw LimitError("keyframe upload of " + std::to_string(begin.total_bytes()) +
                         " bytes exceeds max_keyframe_bytes (" + std::to_string(d_.config.limits.max_keyframe_bytes) + ")");
      staging.dir = stagingDir(d_.config);
      UploadReceiver rx(staging.dir, d_.config.limits.max_keyframe_bytes, 1, "keyframe upload");
      std::string name;
      bool ended = false;
      while (!ended && reader->Read(&m)) {
        if (ctx->IsCancelled()) return {grpc::StatusCode::CANCELLED, "upload cancelled"};
        if (m.has_file()) {
          rx.header(m.file());
          name = m.file().path();
        } else if (m.has_chunk()) {
          rx.chunk(m.chunk());
        } else if (m.has_end()) {
          ended = true;
        } else {
          throw InputError("", "AddKeyframe", "unexpected message in the upload stream");
        }
      }
      if (!ended) throw InputError(name, "AddKeyframe", "the upload stream ended before UploadEnd: truncated upload");
      rx.finish();
      if (name.empty()) throw InputError("", "AddKeyframe", "no file was uploaded");
      source_path = (fs::path(staging.dir) / name).string();
      shown = "uploaded keyframe " + name;
      row.bytes = rx.bytes();
    }
    // One file per keyframe: the medium's keyframe times are unique floats, so the exact bits of
    // float(time) name it (the 4 decimals are for people; 100.00001 and 100.00002 differ in the bits).
    const float ftime = float(row.time);
    uint32_t bits = 0;
    std::memcpy(&bits, &ftime, sizeof bits);
    char stem[80];
    std::snprintf(stem, sizeof stem, "t%012.4f_%08x", row.time, unsigned(bits));
    const fs::path kdir = fs::path(d_.config.data_dir) / "scenes" / row.scene_id / "keyframes";
    fs::create_directories(kdir);
    const fs::path dest = kdir / ((row.medium.empty() ? std::string("medium0") : row.medium) + "_" + stem + ".vdb");
    const fs::path tmp = dest.string() + ".part";
    fs::copy_file(source_path, tmp, fs::copy_options::overwrite_existing);
    row.file = dest.string();
    // A refused keyframe leaves neither its staging copy nor its moved file; its error names the
    // user's file.
    bool moved = false;
    auto refusingCleanly = [&](auto&& step) {
      try {
        step();
      } catch (const InputError& e) {
        std::error_code ec;
        fs::remove(tmp, ec);
        throw namingUserFile(e, tmp.string(), shown);
      } catch (...) {
        std::error_code ec;
        fs::remove(moved ? dest : tmp, ec);
        throw;
      }
    };
    // First read by a child process (a file that crashes OpenVDB's reader takes the child down),
    // before the scene's work lock: jobs on the scene go on while it runs.
    refusingCleanly([&] {
      requireVdbMagic(tmp.string());
      checkVdbInChild(tmp.string(), row.grid);
    });
    KeyframeAttach attached = KeyframeAttach::Added;
    {
      // Validate and attach under the scene's work lock: no job renders while the medium changes.
      std::unique_lock<std::timed_mutex> lock(held->work_mutex, std::defer_lock);
      while (!lock.try_lock_for(std::chrono::milliseconds(200)))
        if (ctx->IsCancelled()) return {grpc::StatusCode::CANCELLED, "cancelled while waiting for the scene"};
      // Once the medium holds the keyframe, the file goes into place and its row into the journal
      // (addKeyframeToScene): a failure there (disk full, journal error) takes the keyframe out
      // again, so the held scene is never ahead of the journal.
      auto persist = [&] {
        fs::rename(tmp, dest);
        moved = true;
        d_.journal.insertKeyframe(row);
      };
      refusingCleanly([&] { attached = addKeyframeToScene(*held, row, tmp.string(), /*refuse_different=*/true, persist); });
      if (attached == KeyframeAttach::AlreadyHeld) {  // the same smoke again: the held file stays
        std::error_code ec;
        fs::remove(tmp, ec);
      }
    }
    slog()->info("scene '{}': keyframe t={} s {} ({} bytes, medium '{}', grid '{}')", row.scene_id, row.time,
                 attached == KeyframeAttach::Added    ? "added"
                 : attached == KeyframeAttach::Listed ? "listed (the scene's own keyframe, the same smoke)"
                                                      : "already held (the same smoke; nothing changed)",
                 row.bytes, row.medium, row.grid);
    resp->set_time(row.time);
    resp->set_file(dest.filename().string());
    resp->set_bytes(row.bytes);
    resp->set_medium(row.medium);
    return grpc::Status::OK;
  });
}

// --- jobs ---------------------------------------------------------------------------------------

grpc::Status JobServiceImpl::SubmitStudy(grpc::ServerContext* ctx, const v1::SubmitStudyRequest* req,
                                         v1::SubmitStudyResponse* resp) {
  return guardedCall("SubmitStudy", [&]() -> grpc::Status {
    checkToken(ctx, d_.config.token);
    const auto s = d_.jobs.submit(req->study_json(), req->priority(), req->method(),
                                  req->client_name().empty() ? ctx->peer() : req->client_name() + "@" + ctx->peer());
    resp->set_job_id(s.id);
    resp->set_frames(uint32_t(s.frames));
    return grpc::Status::OK;
  });
}

grpc::Status JobServiceImpl::WatchJob(grpc::ServerContext* ctx, const v1::WatchJobRequest* req,
                                      grpc::ServerWriter<v1::JobEvent>* w) {
  return guardedCall("WatchJob", [&]() -> grpc::Status {
    checkToken(ctx, d_.config.token);
    auto v = d_.jobs.view(req->job_id());
    if (!v) throw NotFoundError("no job '" + req->job_id() + "'");
    std::set<int> sent(req->skip_frames().begin(), req->skip_frames().end());
    const auto gone = grpc::Status(grpc::StatusCode::CANCELLED, "the client went away");
    uint64_t version = v->version;
    auto sendStatus = [&](const JobView& jv) {
      v1::JobEvent ev;
      fillStatus(jv, ev.mutable_status());
      return w->Write(ev);
    };
    if (!sendStatus(*v)) return gone;
    auto last_status = std::chrono::steady_clock::now();
    for (;;) {
      if (ctx->IsCancelled()) return grpc::Status(grpc::StatusCode::CANCELLED, "watch cancelled or deadline exceeded");
      v = d_.jobs.view(req->job_id());
      version = v->version;
      if (req->frames()) {
        for (const FrameRow& f : v->frames) {
          if (sent.count(f.index)) continue;
          v1::JobEvent b;
          auto* fb = b.mutable_frame();
          fb->set_index(uint32_t(f.index));
          fb->set_time(f.time);
          fb->set_width(uint32_t(f.width));
          fb->set_height(uint32_t(f.height));
          fb->set_files(uint32_t(f.files.size()));
          fb->set_metrics_json(f.stats_json);
          if (!w->Write(b)) return gone;
          for (const FileRow& file : f.files)
            if (!streamFile(ctx, w, v->dir, file, d_.config.limits.stream_chunk_bytes)) return gone;
          v1::JobEvent e;
          e.mutable_frame_end()->set_index(uint32_t(f.index));
          if (!w->Write(e)) return gone;
          sent.insert(f.index);
        }
      }
      if (isTerminal(v->row.state)) {
        if (req->frames() && v->row.state == JobState::Succeeded) {
          // The study's other results (a visibility study's rows.csv, rows.json, report.html and
          // sign views, in sub-folders too), then study_stats.json last, once the job is done.
          std::set<std::string> frame_files{"study_stats.json"};
          for (const FrameRow& f : v->frames)
            for (const FileRow& file : f.files) frame_files.insert(file.path);
          std::vector<std::string> results;
          for (const auto& e : fs::recursive_directory_iterator(v->dir)) {
            if (!e.is_regular_file()) continue;
            const std::string rel = fs::relative(e.path(), v->dir).generic_string();
            const std::string name = e.path().filename().string();
            if (frame_files.count(rel) || name.empty() || name[0] == '.' || rel.find(".part") != std::string::npos)
              continue;
            results.push_back(rel);
          }
          std::sort(results.begin(), results.end());
          results.push_back("study_stats.json");
          for (const std::string& rel : results) {
            const fs::path file = fs::path(v->dir) / rel;
            if (!fs::exists(file)) continue;
            FileRow f{rel, uint64_t(fs::file_size(file)), sha256File(file.string())};
            if (!streamFile(ctx, w, v->dir, f, d_.config.limits.stream_chunk_bytes)) return gone;
          }
        }
        sendStatus(*v);
        return grpc::Status::OK;
      }
      const auto now = std::chrono::steady_clock::now();
      if (now - last_status > std::chrono::milliseconds(250)) {
        if (!sendStatus(*v)) return gone;
        last_status = now;
      }
      d_.jobs.waitChange(req->job_id(), version, std::chrono::milliseconds(250));
    }
  });
}

grpc::Status JobServiceImpl::CancelJob(grpc::ServerContext* ctx, const v1::CancelJobRequest* req, v1::JobStatus* resp) {
  return guardedCall("CancelJob", [&]() -> grpc::Status {
    checkToken(ctx, d_.config.token);
    fillStatus(d_.jobs.cancel(req->job_id()), resp);
    return grpc::Status::OK;
  });
}

grpc::Status JobServiceImpl::GetJob(grpc::ServerContext* ctx, const v1::GetJobRequest* req, v1::JobStatus* resp) {
  return guardedCall("GetJob", [&]() -> grpc::Status {
    checkToken(ctx, d_.config.token);
    auto v = d_.jobs.view(req->job_id());
    if (!v) throw NotFoundError("no job '" + req->job_id() + "'");
    fillStatus(*v, resp);
    return grpc::Status::OK;
  });
}

grpc::Status JobServiceImpl::ListJobs(grpc::ServerContext* ctx, const v1::ListJobsRequest* req, v1::ListJobsResponse* resp) {
  return guardedCall("ListJobs", [&]() -> grpc::Status {
    checkToken(ctx, d_.config.token);
    for (const JobView& v : d_.jobs.list(req->limit() ? req->limit() : 100, req->active_only()))
      fillStatus(v, resp->add_jobs());
    return grpc::Status::OK;
  });
}

// --- cache --------------------------------------------------------------------------------------

namespace {
std::shared_ptr<HeldScene> requireScene(Daemon& d, const std::string& id) {
  auto h = d.scenes.get(id);
  if (!h) throw NotFoundError("no scene '" + id + "' is held");
  return h;
}
std::unique_lock<std::timed_mutex> lockScene(HeldScene& h, grpc::ServerContext* ctx) {
  std::unique_lock<std::timed_mutex> lock(h.work_mutex, std::defer_lock);
  while (!lock.try_lock_for(std::chrono::milliseconds(200)))
    if (ctx->IsCancelled()) throw PreconditionError("deadline exceeded while a job was using the scene's cache");
  return lock;
}
}  // namespace

grpc::Status CacheServiceImpl::GetCacheStats(grpc::ServerContext* ctx, const v1::CacheStatsRequest* req,
                                             v1::CacheStatsResponse* resp) {
  return guardedCall("GetCacheStats", [&]() -> grpc::Status {
    checkToken(ctx, d_.config.token);
    std::vector<std::shared_ptr<HeldScene>> scenes;
    if (req->scene_id().empty()) scenes = d_.scenes.list();
    else scenes.push_back(requireScene(d_, req->scene_id()));
    for (const auto& h : scenes) {
      auto* s = resp->add_scenes();
      s->set_scene_id(h->id);
      std::unique_lock<std::timed_mutex> lock(h->work_mutex, std::defer_lock);
      if (!lock.try_lock_for(std::chrono::milliseconds(500))) {
        s->set_stats_json(R"({"busy": true, "note": "a job is using this cache; ask again when it finishes"})");
        continue;
      }
      const json st = cacheStateStats(*h->cache);
      s->set_records(st.value("records", uint64_t(0)));
      if (st.contains("records_by_kind") && st["records_by_kind"].is_object())
        for (auto it = st["records_by_kind"].begin(); it != st["records_by_kind"].end(); ++it)
          if (it.value().is_number()) (*s->mutable_records_by_kind())[it.key()] = it.value().get<uint64_t>();
      s->set_memory_bytes(st.value("memory_bytes", uint64_t(0)));
      // hits and misses (fields 5-6) are reserved: the caches do not count lookups per CacheState.
      s->set_stats_json(st.dump());
    }
    return grpc::Status::OK;
  });
}

grpc::Status CacheServiceImpl::SnapshotCache(grpc::ServerContext* ctx, const v1::SnapshotRequest* req,
                                             v1::SnapshotResponse* resp) {
  return guardedCall("SnapshotCache", [&]() -> grpc::Status {
    checkToken(ctx, d_.config.token);
    auto h = requireScene(d_, req->scene_id());
    std::string name = req->name();
    if (name.empty()) {
      name = nowIso();
      for (char& c : name)
        if (c == ':') c = '-';
    }
    if (!isValidId(name)) throw InputError("", "name", "'" + name + "' is not a valid snapshot name ([A-Za-z0-9._-]{1,64})");
    const fs::path path = fs::path(d_.config.data_dir) / "snapshots" / h->id / (name + ".svcache");
    CacheSnapshot snap;
    {
      auto lock = lockScene(*h, ctx);
      snap = serializeCacheState(*h->cache, h->scene.get(), h->tracer.get());
    }
    snap.meta["scene_id"] = h->id;
    snap.meta["scene_digest"] = h->digest;
    snap.meta["created"] = nowIso();
    snap.meta["writer"] = "smokevisd 0.1.0";
    const uint64_t bytes = writeSnapshotFile(snap, path.string());
    resp->set_name(name);
    resp->set_path(path.string());
    resp->set_bytes(bytes);
    resp->set_sha256(sha256File(path.string()));
    spdlog::get("cache")->info("scene '{}': cache snapshot '{}' written ({} bytes, {} sections)", h->id, name, bytes,
                               snap.sections.size());
    return grpc::Status::OK;
  });
}

grpc::Status CacheServiceImpl::RestoreCache(grpc::ServerContext* ctx, const v1::RestoreRequest* req,
                                            v1::RestoreResponse* resp) {
  return guardedCall("RestoreCache", [&]() -> grpc::Status {
    checkToken(ctx, d_.config.token);
    auto h = requireScene(d_, req->scene_id());
    if (!isValidId(req->name())) throw InputError("", "name", "not a valid snapshot name");
    const fs::path path = fs::path(d_.config.data_dir) / "snapshots" / h->id / (req->name() + ".svcache");
    if (!fs::exists(path)) throw NotFoundError("no snapshot '" + req->name() + "' for scene '" + h->id + "'");
    const std::string shown = h->id + "/" + req->name() + ".svcache";
    auto refused = [&](const InputError& e) {
      std::string msg = e.what();
      if (auto p = msg.find(path.string()); p != std::string::npos) msg.replace(p, path.string().size(), shown);
      return PreconditionError("snapshot refused, the held cache is unchanged: " + msg);
    };
    CacheSnapshot snap;
    try {
      snap = readSnapshotFile(path.string());  // checks magic, version, checksum: all or nothing
    } catch (const InputError& e) {
      throw refused(e);
    }
    if (snap.meta.value("scene_digest", std::string()) != h->digest)
      throw PreconditionError("snapshot '" + req->name() + "' was taken of a different version of scene '" + h->id +
                              "'; the held cache is unchanged");
    std::shared_ptr<CacheState> fresh;
    {
      // Decoded into a new state against this scene (the volume and spatio-temporal records refer
      // to it), under the scene's lock (a keyframe being added changes its media), then swapped in.
      auto lock = lockScene(*h, ctx);
      try {
        fresh = deserializeCacheState(snap, shown, h->scene.get(), h->tracer.get());
      } catch (const InputError& e) {
        throw refused(e);
      }
      h->cache = fresh;
    }
    const json st = cacheStateStats(*fresh);
    resp->set_records(st.value("records", uint64_t(0)));
    resp->set_stats_json(st.dump());
    spdlog::get("cache")->info("scene '{}': cache restored from snapshot '{}' ({} records)", h->id, req->name(),
                               resp->records());
    return grpc::Status::OK;
  });
}

}  // namespace smokevis::server
