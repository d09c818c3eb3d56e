// `--method aric` on a scene with media (METHOD.md 2-3, issue 7): surface ARIC records for the
// surfaces, volume ARIC records for the smoke, rendering from records only:
//   L(pixel) = sum_j T_j (1 - e^{-sigma_t dt}) sigma_s/sigma_t phi(x_j)/4pi  +  T(x_s) L_s(x_s),
//   L_s = L_e + rho/pi E(x_s)   (E interpolated from the surface records, whose sample paths and
//   light samples see the smoke: core/integrator.h PathTracer with media, cache/record_sampling.h).
#include <chrono>
#include <sstream>

#include "cache/cache_job.h"
#include "cache/cache_state.h"

namespace smokevis {

VolumeCacheParams volumeParamsFor(const CacheParams& p, const RenderSettings& settings) {
  VolumeCacheParams v;
  v.chi = float(p.chi);
  v.zone = p.volume_zone;
  v.sphere_a = float(p.a);
  v.rho = float(p.rho);
  v.rmin = float(p.rmin);
  v.rmax = float(p.rmax);
  v.record_samples = std::max(12, p.record_samples);
  v.direct_samples = std::max(8, p.record_samples / 4);
  v.time = settings.time;
  v.seed = settings.seed;
  return v;
}

namespace {

std::string keyOf(const char* what, const Scene& scene, const RayTracer& tracer, const CacheParams& p,
                  const RenderSettings& rs) {
  std::ostringstream o;
  o << what << ' ' << p.rho << ' ' << p.alpha_max_deg << ' ' << p.rmin << ' ' << p.rmax << ' ' << p.record_samples
    << ' ' << p.chi << ' ' << rs.seed << ' ' << static_cast<const void*>(&scene) << ' '
    << static_cast<const void*>(&tracer) << volumeZoneKeyToken(p.volume_zone, p.a) << smokeStateKey(scene, rs.time);
  return o.str();
}

}  // namespace

// Render: volume records along the ray, surface records at its end.
Image renderFromRecords(const Scene& scene, const AricCache& surf, const VolumeCache& vol, const Camera& camera,
                        const RenderSettings& settings, tbb::task_arena& arena, VolumeCacheStats* vst,
                        uint64_t* surface_misses) {
  std::atomic<uint64_t> misses{0};
  const SurfaceTermFn surface = [&](const SurfaceHit& h, const Vec3& n, const Vec3& wo, TrackingRng&, uint64_t*) {
    Spectrum L(0.0f);
    if (h.light >= 0) L += areaRadiance(scene.lights[h.light], h.ng, wo);
    if (!reflectsLight(scene, h)) return L;
    const Spectrum& rho = scene.materials[h.material].reflectance;
    Spectrum E(0.0f);
    if (!surf.lookup(h.p, n, &E) && !surf.lookupRelaxed(h.p, n, &E)) {
      ++misses;
      return L;
    }
    return L + rho * E * kInvPi;
  };
  Image image = vol.render(camera, settings, arena, surface, vst);
  *surface_misses += misses.load();
  return image;
}

MethodResult renderAricWithMedia(const Scene& scene, const RayTracer& tracer, const Camera& camera,
                                 const RenderSettings& settings, const CacheParams& params, CacheState* state,
                                 const ProgressCallback& progress) {
  CacheJob job(params, state, settings);
  state = &job.state();
  tbb::task_arena& arena = job.arena();

  // Surface records (fill 0..0.4 of the progress).
  AricCache& surf = aricOf(*state, scene, params, settings);  // shared with `illuminance --method aric`
  const size_t surf_before = surf.records().size();
  AricCreateStats cs;
  ProgressCallback fill_progress;
  if (progress) fill_progress = [&progress](double f) { return progress(0.4 * f); };
  FillStats fs = surf.fillFromCamera(scene, tracer, camera, arena, &cs, fill_progress);
  // Then at the render's own (jittered) samples, so that every point the render shades has a
  // record (as the surface-only path does, cache/cache_methods.cpp).
  const FillStats fs2 = surf.fillFromRenderSamples(scene, tracer, camera, settings, arena, &cs);
  fs.computed += fs2.computed;
  fs.inserted += fs2.inserted;
  fs.rejected += fs2.rejected;
  const double surface_fill_s = job.seconds();

  // Volume records.
  const std::string vk = keyOf("volume", scene, tracer, params, settings);
  if (!state->volume || state->volume_key != vk) {
    state->volume = std::make_unique<VolumeCache>(scene, tracer, volumeParamsFor(params, settings));
    state->volume_key = vk;
  }
  VolumeCache& vol = *state->volume;
  if (progress && !progress(0.4)) return {};
  const size_t vol_before = vol.records().size();
  VolumeCacheStats vst;
  vol.fill(camera, arena, &vst);
  const double fill_s = job.seconds();
  if (progress && !progress(0.7)) return {};

  MethodResult r;
  uint64_t surface_misses = 0;
  r.image = renderFromRecords(scene, surf, vol, camera, settings, arena, &vst, &surface_misses);
  if (!params.records_png.empty()) surf.writeRecordsPng(r.image, camera, tracer, params.records_png);
  if (progress) progress(1.0);
  r.stats = {{"method", "aric"},
             {"wall_seconds", job.seconds()},
             {"fill_seconds", fill_s},
             {"surface_fill_seconds", surface_fill_s},
             {"volume_fill_seconds", vst.fill_seconds},
             {"render_seconds", vst.render_seconds},
             {"rays", cs.rays + vst.rays},
             {"records", surf.records().size()},
             {"records_created", fs.inserted + (vol.records().size() - vol_before)},
             {"records_reused", surf_before + vol_before},
             {"surface_records_created", fs.inserted},
             {"records_discarded", fs.computed - fs.inserted - fs.rejected},
             {"volume_records", vol.records().size()},
             {"volume_zone", volumeZoneName(vol.params().zone)},
             {"volume_records_created", vol.records().size() - vol_before},
             {"volume_records_discarded", vst.computed - (vol.records().size() - vol_before) - vst.rejected_nonfinite},
             {"bytes_per_record", sizeof(AricRecord)},
             {"bytes_per_volume_record", VolumeRecord::bytes()},
             {"cache_memory_bytes", surf.memoryBytes() + vol.memoryBytes()},
             {"render_misses", surface_misses},
             {"volume_render_misses", vst.render_misses},
             {"volume_render_relaxed", vst.render_relaxed},
             {"volume_render_points", vst.render_points},
             {"render_edge_pixels", vst.render_edge_pixels},
             {"render_edge_samples", vst.render_edge_samples},
             {"volume_segments", vst.segments},
             {"volume_segments_skipped", vst.segments_skipped},
             {"axes_cut_by_rho", cs.axes_cut},
             // cs.nonfinite already counts the rejected surface records (fs.rejected): once each
             {"nonfinite_rejected", cs.nonfinite + vst.rejected_nonfinite}};
  return r;
}

}  // namespace smokevis
