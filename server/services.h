#pragma once
// The gRPC services of smokevis.v1 (proto/smokevis/v1/*.proto) over the registry, the job
// manager and the journal. Every handler checks the bearer token first and runs inside
// guardedCall(), so no client input can throw past the RPC boundary.
#include <memory>
#include <string>

#include "server/config.h"
#include "server/job_manager.h"
#include "server/journal.h"
#include "server/scene_registry.h"
#include "smokevis/v1/cache.grpc.pb.h"
#include "smokevis/v1/jobs.grpc.pb.h"
#include "smokevis/v1/scenes.grpc.pb.h"

namespace smokevis::server {

struct Daemon {  // what the services share
  const ServerConfig& config;
  Journal& journal;
  SceneRegistry& scenes;
  JobManager& jobs;
};

// Throws AuthError unless the call carries "authorization: Bearer <token>" (when a token is set).
void checkToken(const grpc::ServerContext* ctx, const std::string& token);

class SceneServiceImpl final : public v1::SceneService::Service {
 public:
  explicit SceneServiceImpl(Daemon& d) : d_(d) {}
  grpc::Status UploadScene(grpc::ServerContext*, grpc::ServerReader<v1::SceneUploadMessage>*, v1::SceneInfo*) override;
  grpc::Status LoadScenePath(grpc::ServerContext*, const v1::LoadScenePathRequest*, v1::SceneInfo*) override;
  grpc::Status ListScenes(grpc::ServerContext*, const v1::ListScenesRequest*, v1::ListScenesResponse*) override;
  grpc::Status UnloadScene(grpc::ServerContext*, const v1::UnloadSceneRequest*, v1::UnloadSceneResponse*) override;
  grpc::Status AddKeyframe(grpc::ServerContext*, grpc::ServerReader<v1::KeyframeUploadMessage>*,
                           v1::KeyframeInfo*) override;

 private:
  Daemon& d_;
};

class JobServiceImpl final : public v1::JobService::Service {
 public:
  explicit JobServiceImpl(Daemon& d) : d_(d) {}
  grpc::Status SubmitStudy(grpc::ServerContext*, const v1::SubmitStudyRequest*, v1::SubmitStudyResponse*) override;
  grpc::Status WatchJob(grpc::ServerContext*, const v1::WatchJobRequest*, grpc::ServerWriter<v1::JobEvent>*) override;
  grpc::Status CancelJob(grpc::ServerContext*, const v1::CancelJobRequest*, v1::JobStatus*) override;
  grpc::Status GetJob(grpc::ServerContext*, const v1::GetJobRequest*, v1::JobStatus*) override;
  grpc::Status ListJobs(grpc::ServerContext*, const v1::ListJobsRequest*, v1::ListJobsResponse*) override;

 private:
  Daemon& d_;
};

class CacheServiceImpl final : public v1::CacheService::Service {
 public:
  explicit CacheServiceImpl(Daemon& d) : d_(d) {}
  grpc::Status GetCacheStats(grpc::ServerContext*, const v1::CacheStatsRequest*, v1::CacheStatsResponse*) override;
  grpc::Status SnapshotCache(grpc::ServerContext*, const v1::SnapshotRequest*, v1::SnapshotResponse*) override;
  grpc::Status RestoreCache(grpc::ServerContext*, const v1::RestoreRequest*, v1::RestoreResponse*) override;

 private:
  Daemon& d_;
};

}  // namespace smokevis::server
