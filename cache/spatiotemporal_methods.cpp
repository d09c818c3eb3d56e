// The study-level entry points of the spatio-temporal cache (cache/render_methods.h; the cache
// itself is cache/spatiotemporal_aric.h): which studies use it, the build pass over a study's
// instants, and the render of one instant; the CacheState keeps the records between studies.
#include <algorithm>
#include <numeric>
#include <sstream>

#include "cache/cache_job.h"
#include "cache/cache_state.h"
#include "core/error.h"

namespace smokevis {

namespace {
std::string temporalKey(const Scene& scene, const RayTracer& tracer, const CacheParams& p, const RenderSettings& rs) {
  // Everything that shapes the records except the keyframes (the cache follows those itself).
  std::ostringstream o;
  o << "spatio-temporal " << p.rho << ' ' << p.alpha_max_deg << ' ' << p.rmin << ' ' << p.rmax << ' '
    << p.record_samples << ' ' << p.chi << ' ' << p.grow_lifetimes << ' ' << rs.seed << ' ' << rs.spp << ' ' << static_cast<const void*>(&scene)
    << ' ' << static_cast<const void*>(&tracer) << volumeZoneKeyToken(p.volume_zone, p.a);
  const AricSettings as = aricSettingsFor(scene, p, rs.seed);  // the surface records' own rho / samples
  o << " surface " << as.rho << ' ' << as.samples;
  return o.str();
}

// [choice] docs/method.md: the temporal model's tolerance is the user's rho (the same relative
// photometric tolerance as the spatial rho test), lifetimes at most 4 keyframe steps, fade zones
// HOLD R_start / R_end (the slides' "zones constantes"): continuing the quadratic a step beyond its
// nodes doubled the error of a smoke room's frames (relRMSE 0.19 vs 0.11 against the converged
// path tracer, per-frame ARIC 0.14; tests/cache/spatiotemporal_aric_test.cpp's scene).
LifetimeParams lifetimeFor(const CacheParams& p) {
  LifetimeParams lp;
  lp.rho = p.rho;
  lp.extrapolate_fades = false;
  lp.grow = p.grow_lifetimes;
  return lp;
}
}  // namespace

bool usesSpatioTemporalCache(const std::string& method, const Scene& scene) {
  if (method != "aric") return false;
  for (const auto& m : scene.media)
    if (m->keyframes().size() > 1) return true;
  return false;
}

std::vector<nlohmann::json> buildSpatioTemporal(const Scene& scene, const RayTracer& tracer,
                                                const std::vector<StudyInstant>& instants, const RenderSettings& rs,
                                                const CacheParams& params, CacheState* state,
                                                const std::function<bool(size_t)>& on_instant,
                                                nlohmann::json* summary) {
  if (!state) throw std::invalid_argument("buildSpatioTemporal: no cache state");
  CacheJob job(params, state, rs);
  tbb::task_arena& arena = job.arena();
  nlohmann::json sum = nlohmann::json::object();
  const std::string key = temporalKey(scene, tracer, params, rs);
  bool fresh = !state->temporal || state->temporal_key != key;
  if (!fresh && !state->temporal->sync(scene, arena, &sum)) fresh = true;  // keyframes changed otherwise
  if (fresh) {
    state->temporal = std::make_unique<SpatioTemporalAric>(scene, tracer, params, rs, lifetimeFor(params));
    state->temporal_key = key;
    sum["records_extended"] = 0;
  }
  sum["fresh_cache"] = fresh;
  SpatioTemporalAric& c = *state->temporal;
  c.setPath(instants);
  std::vector<size_t> order(instants.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return instants[a].time < instants[b].time; });
  std::vector<nlohmann::json> out(instants.size());
  for (size_t i : order) {
    if (on_instant && !on_instant(i)) return {};
    out[i] = c.build(instants[i], arena);
  }
  sum["records_total"] = c.surfaceRecords() + c.volumeRecords();
  sum["keyframes"] = c.axis().size();
  if (summary) *summary = sum;
  return out;
}

MethodResult renderSpatioTemporal(const Scene& scene, const RayTracer& tracer, const StudyInstant& instant,
                                  const RenderSettings& rs, const CacheParams& params, CacheState* state,
                                  const ProgressCallback& progress) {
  if (!state) throw std::invalid_argument("renderSpatioTemporal: no cache state");
  CacheJob job(params, state, rs);
  if (!state->temporal || state->temporal_key != temporalKey(scene, tracer, params, rs))
    throw InputError("", "method", "the spatio-temporal cache was not built for these settings (build first)");
  return state->temporal->render(instant, job.arena(), progress);
}

}  // namespace smokevis
