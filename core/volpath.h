#pragma once
// Volumetric spectral path tracer: the reference when the scene has participating media
// (renderPathTraced dispatches here only when scene.media is non-empty; a scene without media runs
// none of this code). Solves the RTE of METHOD.md section 0 with
//  * free-flight sampling by spectral tracking against the per-medium majorant grids
//    (sampleFreeFlight, core/media.h; Kutz et al. 2017) -- unbiased per band for chromatic
//    extinction with the whole 41-band spectrum on one path;
//  * next-event estimation at every real scattering vertex and every surface vertex, shadow rays
//    weighted by the transmittance (analytic for homogeneous media, ratio tracking otherwise);
//  * MIS (power heuristic, Veach & Guibas 1995) between NEE and phase/BSDF sampling for area
//    lights; the direction pdfs alone enter the weights, the transmittance being estimated
//    independently and unbiasedly by both strategies;
//  * volume emission sigma_a L_e collected at every tentative collision (pbrt-v4 volpath);
//  * unlimited multiple scattering with Russian roulette (no maximum depth).
//
// Sampler dimensions: kDimsPerBounce per vertex (light select 1, light point 2, direction 2, RR 1,
// tracking seed 2); the variable number of random numbers the trackers need comes from a
// TrackingRng seeded from the two seed dimensions, so images are identical for any thread count.
#include <cstdint>

#include "core/film.h"
#include "core/geometry.h"
#include "core/integrator.h"
#include "core/light_sampler.h"
#include "core/media.h"
#include "core/scene.h"

namespace smokevis {

class Sampler;

// What the first segment of a path met (for the caches, which turn it into an equivalent source).
struct VolPathFirst {
  enum Kind : uint8_t { None, Surface, Medium } kind = None;  // the first real event
  Vec3 p;                 // its position
  float t = 0;            // its distance along the first ray
  bool has_hit = false;   // the first ray hit a surface (geometric, whether or not smoke scattered first)
  SurfaceHit hit;         // that hit
  Spectrum Le{0.0f};      // kind == Surface: emission seen there times the path weight (tau)
};

class VolPathTracer {
 public:
  static constexpr uint32_t kDimsPerBounce = 8;

  // `time`: simulation time (s) at which the smoke keyframes are blended.
  // max_volume_scatterings >= 0 ends paths after that many real scattering events in media (their
  // NEE included): 1 gives single scattering only (validation, and the single-scattering part of
  // volume records). -1 (default): unlimited, the unbiased reference.
  VolPathTracer(const Scene& scene, const RayTracer& tracer, float time, int max_volume_scatterings = -1);
  // Spectral radiance arriving at ray.o along -ray.d (ray.d unit), unbiased; `rays` counts ray casts.
  // prev_pdf > 0: the ray was sampled at a diffuse surface with that solid-angle pdf (MIS with NEE
  // done at its origin).
  Spectrum Li(const Ray& ray, Sampler& sampler, uint64_t* rays, float prev_pdf = 0.0f) const {
    PathStart s;
    s.prev_pdf = prev_pdf;
    return Li(ray, sampler, rays, s, nullptr);
  }
  // As above, with PathStart (first_emission = false: surface emission at the first vertex is left
  // out, so that a cache can estimate it as direct light; volume emission is always counted, no
  // cache samples it apart) and what the first segment met.
  Spectrum Li(const Ray& ray, Sampler& sampler, uint64_t* rays, const PathStart& start, VolPathFirst* first) const;
  // Spectral irradiance at surface point p with unit normal n, one sample (NEE + pi Li(cosine)).
  Spectrum irradianceSample(const Vec3& p, const Vec3& n, Sampler& sampler, uint64_t* rays) const;
  float time() const { return time_; }
  const LightSampler& lightSampler() const { return lights_; }

 private:
  // NEE at a point: light sample weighted by visibility x transmittance. n = 0 for a volume point.
  bool sampleLight(const Vec3& p, const Vec3& n, float u_select, Vec2 u, TrackingRng& rng, uint64_t* rays,
                   LightSample* ls, Spectrum* Tr) const;
  const Scene& scene_;
  const RayTracer& tracer_;
  LightSampler lights_;
  float time_;
  int max_volume_scatterings_;
};

Image renderVolPathTraced(const Scene& scene, const RayTracer& tracer, const Camera& camera,
                          const RenderSettings& settings, RenderStats* stats, const ProgressCallback& progress = {});

}  // namespace smokevis
