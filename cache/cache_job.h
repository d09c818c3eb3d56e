#pragma once
// The preamble every cache entry point shares (renderCached, irradianceCached in
// cache/cache_methods.cpp; renderAricWithMedia in cache/volume_methods.cpp can use it too): the
// cache parameters checked, the caller's CacheState or a fresh one for this call only, its mutex
// held for the whole call (one job at a time per scene), the start time (taken once the lock is
// held) and a TBB arena with the settings' thread count.
//
//   CacheJob job(params, state, settings);   // throws InputError for bad parameters
//   AricCache& c = ...(job.state());  c.fill(..., job.arena(), ...);  stats["wall_seconds"] = job.seconds();
#include <chrono>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>

#include <tbb/task_arena.h>

#include "cache/cache_state.h"
#include "core/media.h"
#include "core/scene.h"

namespace smokevis {

// The part of a cache's key that says which smoke its records saw: empty when no medium has
// keyframes (the records do not depend on the time), else the time and every keyframe's time (the
// daemon may add a keyframe to a scene it holds).
inline std::string smokeStateKey(const Scene& scene, float time) {
  bool varying = false;
  for (const auto& m : scene.media)
    if (m->keyframes().size() > 1) varying = true;
  if (!varying) return {};
  std::ostringstream o;
  o << " t=" << time;
  for (const auto& m : scene.media)
    for (const auto& k : m->keyframes()) o << ' ' << k.time;
  return o.str();
}

class CacheJob {
 public:
  CacheJob(const CacheParams& params, CacheState* state, const RenderSettings& settings)
      : local_(checkedLocalState(params, state)),
        state_(state ? state : local_.get()),
        lock_(state_->mutex),
        t0_(std::chrono::steady_clock::now()),
        arena_(settings.threads > 0 ? settings.threads : tbb::task_arena::automatic) {}
  CacheJob(const CacheJob&) = delete;
  CacheJob& operator=(const CacheJob&) = delete;

  CacheState& state() { return *state_; }
  tbb::task_arena& arena() { return arena_; }
  // Seconds since the job started (lock held).
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }

 private:
  // Validates first (nothing is created or locked for bad parameters); a state only when the
  // caller has none.
  static std::shared_ptr<CacheState> checkedLocalState(const CacheParams& params, CacheState* state) {
    validateCacheParams(params);
    return state ? nullptr : makeCacheState();
  }
  std::shared_ptr<CacheState> local_;
  CacheState* state_;
  std::lock_guard<std::mutex> lock_;
  std::chrono::steady_clock::time_point t0_;
  tbb::task_arena arena_;
};

}  // namespace smokevis
