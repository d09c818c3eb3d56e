#pragma once
// One entry point for every rendering method, so the CLI (`smokevis render|illuminance --method M`)
// and the study runner (daemon and in-process) share it:
//   pt            unbiased spectral (volumetric) path tracer, core/integrator.h (the reference)
//   aric          adaptive-record irradiance cache (METHOD.md §2-4), cache/aric_*.h
//   mdic, hmdic   Ward-record baselines (METHOD.md §1), cache/ward_*.h
// A CacheState carries records between calls (the daemon keeps one per scene), so a second render
// of the same scene reuses what the first created.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cache/volume_zone.h"
#include "core/camera.h"
#include "core/film.h"
#include "core/geometry.h"
#include "core/integrator.h"
#include "core/scene.h"

namespace smokevis {

struct CacheParams {
  double rho = 0.1;              // ARIC illumination-change tolerance (relative)
  double alpha_max_deg = 20.0;   // largest normal deviation a record accepts
  double rmin = -1, rmax = -1;   // record zone clamp in metres; < 0 = from the scene's size
  int record_samples = 256;      // hemisphere samples per record
  double a = 0.2;                // Ward's accuracy for MDIC/HMDIC
  double chi = 0.05;             // volume-record coverage tolerance
  bool grow_lifetimes = true;    // spatio-temporal lifetimes searched up from one step (cache/temporal_record.h)
  VolumeZone volume_zone = VolumeZone::Adaptive;  // volume-record zones (`--volume-zone`, cache/volume_zone.h)
  std::string records_png;       // if set, write the record overlay image there
};

// Opaque per-scene cache (records of every kind). Defined by the cache implementation.
struct CacheState;
std::shared_ptr<CacheState> makeCacheState();

struct MethodResult {
  Image image;
  nlohmann::json stats;  // at least wall_seconds, rays, nonfinite_rejected, method; caches add more
};

// Throws InputError (field "method") for an unknown method name.
MethodResult renderWithMethod(const std::string& method, const Scene& scene, const RayTracer& tracer,
                              const Camera& camera, const RenderSettings& settings, const CacheParams& params,
                              CacheState* state = nullptr, const ProgressCallback& progress = {});

struct Sensor {
  Vec3 p, n;
};
struct SensorResult {
  Spectrum irradiance;   // W m^-2 nm^-1
  double lux = 0;        // photometric(irradiance)
  double lux_stderr = 0; // standard error of lux (0 where the method gives none)
  // pt: how many of the N samples carried light (lux > 0). 0 means no path reached the sensor, so
  // lux = 0 ± 0 says "below what N samples resolve", not "dark". -1: the method does not count them.
  int64_t samples_nonzero = -1;
};
std::vector<SensorResult> irradianceWithMethod(const std::string& method, const Scene& scene,
                                               const RayTracer& tracer, const std::vector<Sensor>& sensors,
                                               int samples, const RenderSettings& settings,
                                               const CacheParams& params, CacheState* state = nullptr,
                                               nlohmann::json* stats = nullptr);

std::vector<std::string> availableMethods();

// --- spatio-temporal studies (issue 8; METHOD.md section 4; cache/spatiotemporal_aric.h) ---------
// `--method aric` on a study whose smoke has keyframes runs the spatio-temporal cache: a build pass
// over every instant (chronological), then each frame rendered from the records alive at its time.
// The CacheState keeps the records between studies; keyframes the daemon appended since extend the
// open records' lifetimes before the next build (incremental).
struct StudyInstant {
  double time = 0;
  Camera camera;
};
// "aric" on a scene with at least one medium that has two or more keyframes.
bool usesSpatioTemporalCache(const std::string& method, const Scene& scene);
// Pass 1 over `instants` (built in time order; they are also the observer path of the lifetimes'
// visibility test). Returns one statistics object per instant, in the order given (records_created,
// records_reused, ...); *summary gets the cache-level ones (records_extended by new keyframes,
// whether the cache was started afresh). on_instant(i) is called before instant i is built; false
// cancels (the records built so far are kept; an empty vector is returned).
std::vector<nlohmann::json> buildSpatioTemporal(const Scene& scene, const RayTracer& tracer,
                                                const std::vector<StudyInstant>& instants, const RenderSettings& rs,
                                                const CacheParams& params, CacheState* state,
                                                const std::function<bool(size_t)>& on_instant,
                                                nlohmann::json* summary);
// Pass 2: the frame at one instant, from the records only (buildSpatioTemporal first, same rs and
// params; InputError otherwise).
MethodResult renderSpatioTemporal(const Scene& scene, const RayTracer& tracer, const StudyInstant& instant,
                                  const RenderSettings& rs, const CacheParams& params, CacheState* state,
                                  const ProgressCallback& progress = {});

// --- daemon hooks: statistics and snapshots of a CacheState ---------------------------------------
// The daemon calls these with no render running on `state` (it holds the scene's lock).
struct CacheSnapshot;  // cache/snapshot.h: versioned, checksummed container of record sections
// {"records": N, "records_by_kind": {"aric.surface": n, ...}, "memory_bytes": B, ...anything else
//  the caches want to report}. Lookups are not counted per CacheState (each render's stats have
//  render_misses / volume_render_misses), so there are no hit or miss counts here.
nlohmann::json cacheStateStats(const CacheState& state);
// The records as sections (one per record kind); meta["payload_version"] versions their encoding.
// scene / tracer: those the state was filled for (cache/cache_snapshot.h: keys are stored without
// their addresses).
CacheSnapshot serializeCacheState(const CacheState& state, const Scene* scene = nullptr,
                                  const RayTracer* tracer = nullptr);
// A new CacheState from a snapshot, for `scene` / `tracer` (the volume and spatio-temporal caches
// refer to them; without them those sections are refused); throws InputError (naming the file and
// section) on anything it cannot decode, so the caller swaps it in only when it is complete.
std::shared_ptr<CacheState> deserializeCacheState(const CacheSnapshot& snapshot, const std::string& file,
                                                  const Scene* scene = nullptr, const RayTracer* tracer = nullptr);

}  // namespace smokevis
