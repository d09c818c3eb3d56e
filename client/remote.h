#pragma once
// The client side of smokevis.v1: a channel to smokevisd (plaintext on loopback, TLS otherwise;
// the bearer token on every call), scene upload, and the watch stream written to disk as it
// arrives (each file to a temporary name, checked against its size and SHA-256, then renamed).
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "smokevis/v1/cache.grpc.pb.h"
#include "smokevis/v1/jobs.grpc.pb.h"
#include "smokevis/v1/scenes.grpc.pb.h"

namespace smokevis::client {

struct RemoteOptions {
  std::string server;     // HOST:PORT or unix:PATH
  std::string token;      // bearer token ("" = none)
  std::string tls_ca;     // PEM file of the CA that signed the daemon's certificate; "" with tls = system roots
  bool tls = false;
  double timeout = 60;    // seconds, for unary calls and uploads (a watch has none: `job watch --watch-timeout`)
  bool quiet = false;     // no progress bar
};

// The global options (--server, --token-file, --tls, --tls-ca, --timeout), set by cmd_remote.cpp.
RemoteOptions& remoteOptions();

class Remote {
 public:
  explicit Remote(const RemoteOptions& o);
  // A context with the token and, if `timeout_s` > 0, a deadline.
  std::unique_ptr<grpc::ClientContext> context(double timeout_s) const;
  std::unique_ptr<grpc::ClientContext> context() const { return context(opts_.timeout); }
  v1::SceneService::Stub& scenes() { return *scenes_; }
  v1::JobService::Stub& jobs() { return *jobs_; }
  v1::CacheService::Stub& cache() { return *cache_; }
  const RemoteOptions& options() const { return opts_; }

  // Uploads the scene JSON at `scene_path` and the files it references under `scene_id`,
  // unless the daemon already holds exactly these files under that id.
  v1::SceneInfo uploadScene(const std::string& scene_path, const std::string& scene_id);

  // Watches job `id`, writing every streamed file into out_dir ("" = progress only). Returns the
  // final status; throws when the stream breaks before the job ends.
  v1::JobStatus watch(const std::string& id, const std::string& out_dir, double timeout_s = 0);

 private:
  RemoteOptions opts_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::SceneService::Stub> scenes_;
  std::unique_ptr<v1::JobService::Stub> jobs_;
  std::unique_ptr<v1::CacheService::Stub> cache_;
};

// Throws std::runtime_error with the daemon's message ("smokevisd: CODE: message") unless ok.
void check(const grpc::Status& s, const std::string& what);

const char* stateName(v1::JobState s);
// A scene id from a scene path: the scene's directory name, sanitised to [A-Za-z0-9._-].
std::string defaultSceneId(const std::string& scene_path);

}  // namespace smokevis::client
