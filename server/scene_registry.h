#pragma once
// The scenes the daemon holds, each with its BVH and its CacheState (kept alive between jobs).
// A scene is loaded and validated completely before it is installed, so a bad upload never
// replaces a good one; jobs hold a shared_ptr, so unloading or replacing a scene never pulls it
// from under a running job.
#include <map>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <string>
#include <vector>

#include "cache/render_methods.h"
#include "core/geometry.h"
#include "core/scene.h"
#include "server/config.h"
#include "server/journal.h"

namespace smokevis::server {

struct HeldScene {
  std::string id, name, source, dir, scene_file, digest, loaded_at;
  uint64_t bytes = 0;
  std::unique_ptr<Scene> scene;        // declared before tracer: the tracer refers to it
  std::unique_ptr<RayTracer> tracer;
  std::shared_ptr<CacheState> cache;
  std::vector<KeyframeRow> keyframes;  // added with AddKeyframe, in insertion order
  // Guards keyframes and the media's keyframe lists: written (exclusive) when a keyframe is
  // attached, which also holds work_mutex; read (shared) by ListScenes, which does not.
  mutable std::shared_mutex keyframe_mutex;
  // Held while a job renders or the cache is read, snapshotted, restored or extended: CacheState
  // and the scene's media are not shared between concurrent writers.
  std::timed_mutex work_mutex;
};

class SceneRegistry {
 public:
  SceneRegistry(Journal& journal, const ServerConfig& config);

  // Loads DIR/scene_file, checks the limits, installs it under `id` (replacing a held scene of
  // that id) and journals it. Throws InputError / LimitError before touching anything held.
  std::shared_ptr<HeldScene> install(const std::string& id, const std::string& dir, const std::string& scene_file,
                                     const std::string& source, const std::string& digest, uint64_t bytes,
                                     bool journal = true);
  std::shared_ptr<HeldScene> get(const std::string& id) const;  // nullptr if not held
  std::vector<std::shared_ptr<HeldScene>> list() const;
  bool unload(const std::string& id);
  size_t size() const;
  // At start: reinstalls every scene the journal remembers (a failure is logged and skipped).
  void restore();

 private:
  Journal& journal_;
  const ServerConfig& config_;
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<HeldScene>> scenes_;
};

}  // namespace smokevis::server
