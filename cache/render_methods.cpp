#include "cache/render_methods.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <cmath>

#include "cache/cache_state.h"
#include "cache/snapshot.h"
#include "core/error.h"
#include "core/sampler.h"

namespace smokevis {

// CacheState is defined in cache/cache_state.h (surface caches; volume/temporal caches add theirs).
std::shared_ptr<CacheState> makeCacheState() { return std::make_shared<CacheState>(); }

std::vector<std::string> availableMethods() { return {"pt", "aric", "mdic", "hmdic"}; }

static bool isCacheMethod(const std::string& m) { return m == "aric" || m == "mdic" || m == "hmdic"; }

// MDIC and HMDIC are the surface baselines of METHOD.md 2 (issue 4): their render shades the camera
// ray's surface hit with no medium along the ray (no transmittance, no in-scattering), and their
// records carry no smoke time. On a scene with media they would give a wrong image or illuminance,
// so they refuse it.
static void requireSurfaceOnly(const std::string& method, const Scene& scene) {
  if ((method != "mdic" && method != "hmdic") || scene.media.empty()) return;
  throw InputError("", "method",
                   "'" + method + "' is a surface-only baseline and this scene has participating media ('" +
                       scene.media.front()->name() + "'); use --method aric (volume records) or pt");
}

static void requireKnown(const std::string& method) {
  for (const auto& m : availableMethods())
    if (m == method) return;
  std::string have;
  for (const auto& m : availableMethods()) have += (have.empty() ? "" : ", ") + m;
  throw InputError("", "method", "unknown method '" + method + "'; available: " + have);
}

MethodResult renderWithMethod(const std::string& method, const Scene& scene, const RayTracer& tracer,
                              const Camera& camera, const RenderSettings& settings, const CacheParams& params,
                              CacheState* state, const ProgressCallback& progress) {
  requireKnown(method);
  requireSurfaceOnly(method, scene);
  if (method == "aric" && !scene.media.empty())
    return renderAricWithMedia(scene, tracer, camera, settings, params, state, progress);
  if (isCacheMethod(method)) return renderCached(method, scene, tracer, camera, settings, params, state, progress);
  MethodResult r;
  RenderStats st;
  r.image = renderPathTraced(scene, tracer, camera, settings, &st, progress);
  r.stats = {{"method", method}, {"wall_seconds", st.wall_seconds}, {"rays", st.rays},
             {"nonfinite_rejected", st.nonfinite_rejected}};
  return r;
}

namespace {
// Path-traced sensors: `samples` irradiance samples per sensor (PathTracer::irradianceSample), each
// sensor its own sampler stream (so results do not depend on the thread count); the standard error
// of lux is the sample standard deviation / sqrt(N) (conservative for the low-discrepancy sampler).
std::vector<SensorResult> irradiancePathTraced(const Scene& scene, const RayTracer& tracer,
                                               const std::vector<Sensor>& sensors, int samples,
                                               const RenderSettings& settings, nlohmann::json* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  const PathTracer pt(scene, tracer, settings.time);
  std::vector<SensorResult> out(sensors.size());
  const int N = std::max(1, samples);
  std::atomic<uint64_t> rays{0}, rejected{0};
  auto one = [&](size_t i) {
    const Vec3 n = normalize(sensors[i].n);
    Sampler sampler(settings.seed);
    uint64_t r = 0, rej = 0;
    std::array<double, kSpectrumBands> acc{};
    double sum = 0, sum2 = 0;
    int64_t nonzero = 0;
    for (int s = 0; s < N; ++s) {
      sampler.startStream(hashCombine(0x5e4503ull, i), uint32_t(s));
      const Spectrum E = pt.irradianceSample(sensors[i].p, n, sampler, &r);
      if (!E.isFinite()) {
        ++rej;
        continue;
      }
      for (int b = 0; b < kSpectrumBands; ++b) acc[b] += E[b];
      const double lux = photometric(E);
      sum += lux;
      sum2 += lux * lux;
      nonzero += lux > 0;
    }
    SensorResult& res = out[i];
    for (int b = 0; b < kSpectrumBands; ++b) res.irradiance[b] = float(acc[b] / N);
    res.lux = photometric(res.irradiance);
    const double mean = sum / N;
    const double var = N > 1 ? std::max(0.0, (sum2 - N * mean * mean) / (N - 1)) : 0.0;
    res.lux_stderr = std::sqrt(var / N);
    res.samples_nonzero = nonzero;
    rays += r;
    rejected += rej;
  };
  tbb::task_arena arena(settings.threads > 0 ? settings.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, sensors.size()), [&](const tbb::blocked_range<size_t>& rg) {
      for (size_t i = rg.begin(); i != rg.end(); ++i) one(i);
    });
  });
  if (stats) {
    (*stats)["method"] = "pt";
    (*stats)["samples"] = N;
    (*stats)["sensors"] = sensors.size();
    (*stats)["rays"] = rays.load();
    (*stats)["nonfinite_rejected"] = rejected.load();
    (*stats)["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return out;
}
}  // namespace

std::vector<SensorResult> irradianceWithMethod(const std::string& method, const Scene& scene,
                                               const RayTracer& tracer, const std::vector<Sensor>& sensors,
                                               int samples, const RenderSettings& settings,
                                               const CacheParams& params, CacheState* state,
                                               nlohmann::json* stats) {
  requireKnown(method);
  requireSurfaceOnly(method, scene);
  for (size_t i = 0; i < sensors.size(); ++i) {
    const Sensor& s = sensors[i];
    if (!isFinite(s.p) || !isFinite(s.n) || !(lengthSquared(s.n) > 0))
      throw InputError("", "sensors/" + std::to_string(i),
                       "sensor needs a finite position and a finite non-zero normal (x,y,z,nx,ny,nz)");
  }
  if (samples < 1) throw InputError("", "samples", "need at least 1 sample per sensor");
  if (isCacheMethod(method))
    return irradianceCached(method, scene, tracer, sensors, samples, settings, params, state, stats);
  return irradiancePathTraced(scene, tracer, sensors, samples, settings, stats);
}

// Snapshot hooks: stats here; (de)serialisation per record section in cache/cache_snapshot.cpp.
nlohmann::json cacheStateStats(const CacheState& st) {
  const size_t na = st.aric ? st.aric->records().size() : 0, nm = st.mdic ? st.mdic->records().size() : 0,
               nh = st.hmdic ? st.hmdic->records().size() : 0;
  const size_t nv = st.volume ? st.volume->records().size() : 0;
  const size_t nts = st.temporal ? st.temporal->surfaceRecords() : 0, ntv = st.temporal ? st.temporal->volumeRecords() : 0;
  const size_t mem = (st.aric ? st.aric->memoryBytes() : 0) + (st.mdic ? st.mdic->memoryBytes() : 0) +
                     (st.hmdic ? st.hmdic->memoryBytes() : 0) + (st.volume ? st.volume->memoryBytes() : 0) +
                     (st.temporal ? st.temporal->memoryBytes() : 0);
  return {{"records", na + nm + nh + nv + nts + ntv},
          {"records_by_kind",
           {{"aric.surface", na},
            {"mdic.surface", nm},
            {"hmdic.surface", nh},
            {"aric.volume", nv},
            {"aric.spatiotemporal.surface", nts},
            {"aric.spatiotemporal.volume", ntv}}},
          {"memory_bytes", mem}};
}

}  // namespace smokevis
