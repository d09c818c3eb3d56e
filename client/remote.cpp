#include "client/remote.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "client/commands.h"
#include "client/progress_line.h"
#include "core/digest.h"
#include "core/error.h"
#include "core/input_file.h"
#include "study/scene_assets.h"

namespace smokevis::client {
namespace fs = std::filesystem;

RemoteOptions& remoteOptions() {
  static RemoteOptions o;
  return o;
}

namespace {

// A received path must stay inside the output directory.
bool safeRelative(const std::string& p) {
  if (p.empty() || p[0] == '/' || p.find('\\') != std::string::npos) return false;
  for (const auto& part : fs::path(p))
    if (part == ".." || part == ".") return false;
  return true;
}

const char* codeName(grpc::StatusCode c) {
  switch (c) {
    case grpc::StatusCode::CANCELLED: return "CANCELLED";
    case grpc::StatusCode::INVALID_ARGUMENT: return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED: return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND: return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS: return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED: return "PERMISSION_DENIED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION: return "FAILED_PRECONDITION";
    case grpc::StatusCode::UNAVAILABLE: return "UNAVAILABLE";
    case grpc::StatusCode::UNAUTHENTICATED: return "UNAUTHENTICATED";
    case grpc::StatusCode::INTERNAL: return "INTERNAL";
    case grpc::StatusCode::DATA_LOSS: return "DATA_LOSS";
    default: return "ERROR";
  }
}

}  // namespace

void check(const grpc::Status& s, const std::string& what) {
  if (s.ok()) return;
  std::string msg = what + ": smokevisd: " + codeName(s.error_code()) + ": " + s.error_message();
  if (s.error_code() == grpc::StatusCode::UNAVAILABLE) msg += " (is smokevisd running at that address?)";
  if (s.error_code() == grpc::StatusCode::INVALID_ARGUMENT || s.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED ||
      s.error_code() == grpc::StatusCode::NOT_FOUND || s.error_code() == grpc::StatusCode::UNAUTHENTICATED ||
      s.error_code() == grpc::StatusCode::FAILED_PRECONDITION)
    throw UsageError(msg);  // the user's input: exit code 2
  throw std::runtime_error(msg);
}

const char* stateName(v1::JobState s) {
  switch (s) {
    case v1::JOB_STATE_QUEUED: return "queued";
    case v1::JOB_STATE_RUNNING: return "running";
    case v1::JOB_STATE_SUCCEEDED: return "succeeded";
    case v1::JOB_STATE_FAILED: return "failed";
    case v1::JOB_STATE_CANCELLED: return "cancelled";
    default: return "unknown";
  }
}

std::string defaultSceneId(const std::string& scene_path) {
  std::string id = fs::absolute(scene_path).parent_path().filename().string();
  for (char& c : id)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-')) c = '_';
  if (id.empty() || id[0] == '.') id = "scene" + id;
  return id.substr(0, 64);
}

Remote::Remote(const RemoteOptions& o) : opts_(o) {
  if (o.server.empty()) throw UsageError("no daemon named: give --server HOST:PORT (or set SMOKEVIS_SERVER)");
  std::shared_ptr<grpc::ChannelCredentials> creds;
  if (o.tls || !o.tls_ca.empty()) {
    grpc::SslCredentialsOptions ssl;
    if (!o.tls_ca.empty()) ssl.pem_root_certs = readInputFile(o.tls_ca, "the --tls-ca certificate");
    creds = grpc::SslCredentials(ssl);
  } else {
    creds = grpc::InsecureChannelCredentials();
  }
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(8 << 20);
  channel_ = grpc::CreateCustomChannel(o.server, creds, args);
  scenes_ = v1::SceneService::NewStub(channel_);
  jobs_ = v1::JobService::NewStub(channel_);
  cache_ = v1::CacheService::NewStub(channel_);
}

std::unique_ptr<grpc::ClientContext> Remote::context(double timeout_s) const {
  auto ctx = std::make_unique<grpc::ClientContext>();
  if (!opts_.token.empty()) ctx->AddMetadata("authorization", "Bearer " + opts_.token);
  if (timeout_s > 0)
    ctx->set_deadline(std::chrono::system_clock::now() +
                      std::chrono::milliseconds(int64_t(timeout_s * 1000)));
  return ctx;
}

v1::SceneInfo Remote::uploadScene(const std::string& scene_path, const std::string& scene_id) {
  const std::vector<SceneFile> files = collectSceneFiles(scene_path);
  std::vector<std::pair<std::string, std::string>> dig;
  uint64_t total = 0;
  for (const auto& f : files) {
    dig.emplace_back(f.rel_path, f.sha256);
    total += f.size;
  }
  const std::string digest = sceneDigest(dig);
  {  // already held?
    v1::ListScenesResponse list;
    check(scenes().ListScenes(context().get(), {}, &list), "list scenes");
    for (const auto& s : list.scenes())
      // (with keyframes added over gRPC the held scene is not the file: the daemon judges the upload)
      if (s.scene_id() == scene_id && s.digest() == digest && s.keyframes_size() == 0) {
        v1::SceneInfo info = s;
        info.set_already_held(true);
        return info;
      }
  }
  auto ctx = context(std::max(opts_.timeout, 600.0));
  v1::SceneInfo info;
  auto writer = scenes().UploadScene(ctx.get(), &info);
  v1::SceneUploadMessage m;
  auto* b = m.mutable_begin();
  b->set_scene_id(scene_id);
  b->set_scene_file(files[0].rel_path);
  b->set_total_bytes(total);
  b->set_file_count(uint32_t(files.size()));
  b->set_digest(digest);
  bool ok = writer->Write(m);
  ProgressLine bar("upload " + scene_id);
  uint64_t sent = 0;
  std::string buf(256 << 10, '\0');
  for (const auto& f : files) {
    if (!ok) break;
    v1::SceneUploadMessage h;
    h.mutable_file()->set_path(f.rel_path);
    h.mutable_file()->set_size(f.size);
    h.mutable_file()->set_sha256(f.sha256);
    ok = writer->Write(h);
    std::ifstream in(f.abs_path, std::ios::binary);
    uint64_t off = 0;
    while (ok && off < f.size) {
      in.read(buf.data(), std::streamsize(buf.size()));
      const size_t n = size_t(in.gcount());
      if (n == 0) throw InputError(f.abs_path, "", "file shrank while uploading");
      v1::SceneUploadMessage c;
      c.mutable_chunk()->set_offset(off);
      c.mutable_chunk()->set_data(buf.data(), n);
      ok = writer->Write(c);
      off += n;
      sent += n;
      if (!opts_.quiet && total > (4u << 20)) bar.update(double(sent) / double(total));
    }
  }
  if (ok) {
    v1::SceneUploadMessage e;
    e.mutable_end();
    writer->Write(e);
  }
  writer->WritesDone();
  check(writer->Finish(), "upload scene " + scene_path);
  return info;
}

v1::JobStatus Remote::watch(const std::string& id, const std::string& out_dir, double timeout_s) {
  if (!out_dir.empty()) fs::create_directories(out_dir);
  auto ctx = context(timeout_s);
  v1::WatchJobRequest req;
  req.set_job_id(id);
  req.set_frames(!out_dir.empty());
  auto reader = jobs().WatchJob(ctx.get(), req);
  ProgressLine bar("job " + id);
  v1::JobEvent ev;
  v1::JobStatus last;
  bool have_status = false;
  std::ofstream out;
  std::string cur, cur_tmp;
  uint64_t written = 0;
  std::unique_ptr<Sha256> hash;
  uint64_t bytes_total = 0;
  int frames_written = 0;
  while (reader->Read(&ev)) {
    if (ev.has_status()) {
      last = ev.status();
      have_status = true;
      if (!opts_.quiet && last.state() == v1::JOB_STATE_RUNNING)
        bar.update(last.progress(), std::to_string(last.frames_done()) + "/" + std::to_string(last.frames_total()) +
                                        " frames", last.eta_seconds());
    } else if (ev.has_file()) {
      const auto& h = ev.file();
      if (!safeRelative(h.path())) throw std::runtime_error("daemon sent an unsafe file name: " + h.path());
      cur = h.path();
      const fs::path final_path = fs::path(out_dir) / cur;
      fs::create_directories(final_path.parent_path());
      cur_tmp = (final_path.parent_path() / ("." + final_path.filename().string() + ".part")).string();
      out.open(cur_tmp, std::ios::binary | std::ios::trunc);
      if (!out) throw std::runtime_error("cannot write " + cur_tmp);
      written = 0;
      hash = std::make_unique<Sha256>();
    } else if (ev.has_chunk()) {
      const auto& c = ev.chunk();
      if (!hash || c.offset() != written) throw std::runtime_error("stream out of order for " + cur + " (missing chunk)");
      out.write(c.data().data(), std::streamsize(c.data().size()));
      hash->update(c.data().data(), c.data().size());
      written += c.data().size();
      bytes_total += c.data().size();
    } else if (ev.has_trailer()) {
      const auto& t = ev.trailer();
      out.close();
      const std::string got = hash ? hash->hexDigest() : "";
      hash.reset();
      if (!out || written != t.size() || got != t.sha256()) {
        std::error_code ec;
        fs::remove(cur_tmp, ec);
        throw std::runtime_error("file " + cur + " arrived damaged (size " + std::to_string(written) + " of " +
                                 std::to_string(t.size()) + ", checksum " + (got == t.sha256() ? "ok" : "mismatch") + ")");
      }
      fs::rename(cur_tmp, fs::path(out_dir) / cur);
    } else if (ev.has_frame_end()) {
      ++frames_written;
    }
  }
  const grpc::Status st = reader->Finish();
  if (!st.ok()) {
    if (!cur_tmp.empty()) {
      std::error_code ec;
      fs::remove(cur_tmp, ec);
    }
    check(st, "watch job " + id + " (run `smokevis job watch " + id + " --out DIR` to resume)");
  }
  if (!have_status) throw std::runtime_error("watch job " + id + ": the stream ended without a status");
  if (!opts_.quiet) {
    char detail[128];
    std::snprintf(detail, sizeof detail, "(%s, %d frame(s), %.1f MB received)", stateName(last.state()),
                  frames_written, double(bytes_total) / 1e6);
    bar.finish(detail);
  }
  return last;
}

}  // namespace smokevis::client
