#pragma once
// The per-scene persistent cache state behind render_methods.h's opaque CacheState: one cache per
// method, rebuilt when the parameters that shape its records change (a second render of the same
// scene with the same parameters reuses every record and only adds where the new view needs them).
// Snapshot hooks (cache/snapshot.*) serialise the record vectors.
#include <memory>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

#include "cache/aric_cache.h"
#include "cache/render_methods.h"
#include "cache/volume_cache.h"
#include "cache/spatiotemporal_aric.h"
#include "cache/ward_cache.h"

namespace smokevis {

struct CacheState {
  std::mutex mutex;  // one job at a time per scene
  std::string aric_key, mdic_key, hmdic_key;
  std::unique_ptr<AricCache> aric;
  std::unique_ptr<WardCache> mdic, hmdic;
  // Volume ARIC records of scenes with media (cache/volume_methods.cpp). The cache holds references
  // to the scene and tracer it was built for; its key names them, so another scene rebuilds it.
  std::string volume_key;
  std::unique_ptr<VolumeCache> volume;
  // The spatio-temporal records of studies on scenes whose smoke has keyframes (cache/spatiotemporal_aric.h).
  std::string temporal_key;
  std::unique_ptr<SpatioTemporalAric> temporal;
};

// The caches' render / sensor entry points (called by render_methods.cpp for aric, mdic, hmdic).
MethodResult renderCached(const std::string& method, const Scene& scene, const RayTracer& tracer,
                          const Camera& camera, const RenderSettings& settings, const CacheParams& params,
                          CacheState* state, const ProgressCallback& progress);
std::vector<SensorResult> irradianceCached(const std::string& method, const Scene& scene, const RayTracer& tracer,
                                           const std::vector<Sensor>& sensors, int samples,
                                           const RenderSettings& settings, const CacheParams& params,
                                           CacheState* state, nlohmann::json* stats);

// `--method aric` on a scene with media (cache/volume_methods.cpp): surface ARIC records (whose
// sample paths see the smoke) for the surface term, volume ARIC records for the medium; the image is
// integrated along each camera ray from records only. Called by renderWithMethod.
MethodResult renderAricWithMedia(const Scene& scene, const RayTracer& tracer, const Camera& camera,
                                 const RenderSettings& settings, const CacheParams& params, CacheState* state,
                                 const ProgressCallback& progress);
// The image from surface records (at the end of each camera ray) and volume records (along it), as
// `--method aric` renders a scene with media; also the spatio-temporal render (records formed at t).
Image renderFromRecords(const Scene& scene, const AricCache& surf, const VolumeCache& vol, const Camera& camera,
                        const RenderSettings& settings, tbb::task_arena& arena, VolumeCacheStats* vst,
                        uint64_t* surface_misses);
// The state's surface ARIC cache, made anew when the parameters that shape its records change (rho,
// alpha-max, rmin/rmax, record samples, seed and, in a scene with media, the smoke state at
// settings.time). One cache for `render` and `illuminance`, with or without media in the scene.
AricCache& aricOf(CacheState& st, const Scene& scene, const CacheParams& p, const RenderSettings& settings);
// Throws InputError for parameters out of range (rho, alpha-max, a, record-samples, rmin/rmax, chi).
void validateCacheParams(const CacheParams& p);
VolumeCacheParams volumeParamsFor(const CacheParams& p, const RenderSettings& settings);

// Settings of each cache from the user's parameters and the scene's scale.
AricSettings aricSettingsFor(const Scene& scene, const CacheParams& p, uint64_t seed);
WardSettings wardSettingsFor(const Scene& scene, const CacheParams& p, uint64_t seed, WardVariant v);

}  // namespace smokevis
