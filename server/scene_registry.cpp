#include "server/scene_registry.h"

#include "core/input_check.h"

#include <chrono>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "core/error.h"
#include "core/scene_loader.h"
#include "server/keyframes.h"
#include "server/util.h"

namespace smokevis::server {
namespace fs = std::filesystem;

SceneRegistry::SceneRegistry(Journal& journal, const ServerConfig& config) : journal_(journal), config_(config) {}

std::shared_ptr<HeldScene> SceneRegistry::install(const std::string& id, const std::string& dir,
                                                  const std::string& scene_file, const std::string& source,
                                                  const std::string& digest, uint64_t bytes, bool journal) {
  if (!isValidId(id)) throw InputError("", "scene_id", "'" + id + "' is not a valid id ([A-Za-z0-9._-]{1,64})");
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!scenes_.count(id) && scenes_.size() >= config_.limits.max_scenes)
      throw LimitError("the daemon already holds " + std::to_string(scenes_.size()) +
                       " scenes (limit max_scenes); unload one first");
  }
  auto h = std::make_shared<HeldScene>();
  h->id = id;
  h->dir = dir;
  h->scene_file = scene_file;
  h->source = source;
  h->digest = digest;
  h->bytes = bytes;
  h->loaded_at = nowIso();
  const auto t0 = std::chrono::steady_clock::now();
  checkSceneInChild((fs::path(dir) / scene_file).string());  // a file that crashes its reader takes a child down
  h->scene = std::make_unique<Scene>(loadScene((fs::path(dir) / scene_file).string()));
  const uint64_t tris = h->scene->mesh.triangles.size();
  if (tris > config_.limits.max_triangles)
    throw LimitError("scene '" + id + "' has " + std::to_string(tris) + " triangles; the limit is " +
                     std::to_string(config_.limits.max_triangles));
  h->name = h->scene->name.empty() ? id : h->scene->name;
  h->tracer = std::make_unique<RayTracer>(*h->scene);
  h->cache = makeCacheState();
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Validated: now it may replace what is held.
  if (journal) journal_.upsertScene({id, source, dir, scene_file, digest, h->loaded_at, bytes});
  if (!journal) {  // restart: re-add the keyframes journaled for this scene
    for (const KeyframeRow& k : journal_.keyframes(id)) addKeyframeToScene(*h, k, "", /*refuse_different=*/false);
  }
  std::shared_ptr<HeldScene> old;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto& slot = scenes_[id];
    old = slot;
    slot = h;
  }
  spdlog::get("scenes")->info("scene '{}' ({}) loaded from {}: {} triangles, {} lights, {} media in {:.2f} s{}", id,
                              h->name, source, tris, h->scene->lights.size(), h->scene->media.size(), secs,
                              old ? " (replaces the previous version; its cache is dropped)" : "");
  return h;
}

std::shared_ptr<HeldScene> SceneRegistry::get(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = scenes_.find(id);
  return it == scenes_.end() ? nullptr : it->second;
}

std::vector<std::shared_ptr<HeldScene>> SceneRegistry::list() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::shared_ptr<HeldScene>> v;
  for (const auto& [id, s] : scenes_) v.push_back(s);
  return v;
}

size_t SceneRegistry::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return scenes_.size();
}

bool SceneRegistry::unload(const std::string& id) {
  std::shared_ptr<HeldScene> h;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = scenes_.find(id);
    if (it == scenes_.end()) return false;
    h = it->second;
    scenes_.erase(it);
  }
  journal_.deleteScene(id);
  // The daemon's own copies (uploaded files, added keyframes) go with it; a scene loaded from the
  // scene root keeps its files there. Jobs still running hold the loaded scene in memory.
  std::error_code ec;
  const fs::path own = fs::weakly_canonical(fs::path(config_.data_dir) / "scenes" / id, ec);
  const fs::path root = config_.scene_root.empty() ? fs::path() : fs::weakly_canonical(config_.scene_root, ec);
  const std::string r = root.string(), o = own.string();
  if (ec || (!r.empty() && (r == o || r.rfind(o + "/", 0) == 0))) {  // never a scene root inside it
    spdlog::get("scenes")->info("scene '{}' unloaded", id);
    return true;
  }
  const uintmax_t removed = fs::remove_all(own, ec);
  if (ec) spdlog::get("scenes")->warn("scene '{}' unloaded, but {} could not be removed: {}", id, own.string(), ec.message());
  else spdlog::get("scenes")->info("scene '{}' unloaded ({} files removed from {})", id, removed, own.string());
  return true;
}

void SceneRegistry::restore() {
  for (const SceneRow& r : journal_.scenes()) {
    try {
      install(r.id, r.dir, r.scene_file, r.source, r.digest, r.bytes, /*journal=*/false);
    } catch (const std::exception& e) {
      spdlog::get("scenes")->error("scene '{}' from the journal could not be reloaded: {}", r.id, e.what());
    }
  }
}

}  // namespace smokevis::server
