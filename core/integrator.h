#pragma once
// The reference: an unbiased spectral unidirectional path tracer (whole 41-band spectrum per path;
// directions do not depend on wavelength for Lambertian surfaces), next-event estimation with
// multiple importance sampling for emitters, Russian roulette with no maximum depth.
//
//   L(x, wo) = Le(x, wo) + integral (rho/pi) L(x', -wi) cos(theta_i) dwi            (Kajiya 1986)
//
// At every diffuse vertex: one light sample (core/light_sampler.h) and one cosine-weighted BSDF
// sample (pdf cos/pi, so the throughput factor f cos / pdf is rho); area-light contributions reached
// either way are combined with the power heuristic w_a = p_a^2 / (p_a^2 + p_b^2) (Veach & Guibas
// 1995); delta lights (point, spot, directional) are reached by NEE only. Russian roulette from the
// second bounce on with survival probability min(max_lambda beta, 0.99) (unbiased: beta /= q; the
// cap only guarantees termination in a closed rho = 1 enclosure).
//
// Sampler dimensions: a path consumes kDimsPerBounce dimensions per vertex starting at the
// sampler's dimension when Li is called (camera rays: 2 for the pixel position first), so the
// dimension of every decision is fixed whatever the path did before it.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "core/film.h"
#include "core/geometry.h"
#include "core/light_sampler.h"
#include "core/scene.h"

namespace smokevis {

class Sampler;        // core/sampler.h
class VolPathTracer;  // core/volpath.h

struct RenderSettings {
  int spp = 16;
  uint64_t seed = 0;
  int threads = 0;    // 0 = all cores (TBB default)
  float time = 0.0f;  // simulation time (s), selects/blends smoke keyframes
  // Camera samples per pixel at the outlines of directly seen emitters, for the renders that tell
  // where they are (the cache renders; core/tile_renderer.h edgeSamplesPerPixel): < 0 automatic
  // (16 x spp, at most max(spp, 1024)), 0 none, else that many (at least spp).
  int edge_spp = -1;
};

struct RenderStats {
  double wall_seconds = 0;
  uint64_t rays = 0;
  uint64_t nonfinite_rejected = 0;
};

// Called from time to time with the fraction done; return false to cancel (render returns early).
// Called from one thread at a time (serialised), not necessarily the caller's.
using ProgressCallback = std::function<bool(double fraction)>;

// How a path starts (for the caches, which split direct from indirect light).
struct PathStart {
  // > 0: the ray was cosine-sampled at a diffuse surface with this solid-angle pdf, so an area
  // light hit at the first vertex is MIS-weighted against NEE done at the origin. 0: camera or
  // probe ray, emission at the first vertex is counted fully.
  float prev_pdf = 0;
  // false: emission at the first vertex is skipped (indirect light only: pair with NEE-only direct
  // light at the origin, as the Ward caches do).
  bool first_emission = true;
};

// One irradiance sample at (p, n), split into its two estimators; total() is unbiased.
struct IrradianceSampleInfo {
  Spectrum nee;     // light-sampled part (MIS-weighted for area lights, full for delta lights)
  Spectrum cosine;  // pi * L along the cosine-sampled direction wi (MIS-weighted emitter hit included)
  Vec3 wi;          // the cosine-sampled direction (unit)
  float distance = kInfinity;  // to the first hit along wi (infinity if it escaped)
  Vec3 hit_p;       // that hit point
  Spectrum total() const { return nee + cosine; }
};

class PathTracer {
 public:
  static constexpr uint32_t kDimsPerBounce = 6;  // light select (1), light point (2), BSDF (2), RR (1)

  // With participating media in the scene (scene.media non-empty), Li() delegates to the volumetric
  // path tracer (core/volpath.h) at simulation time `time`, and light samples (directIrradiance, the
  // NEE of irradianceSample) are weighted by an unbiased transmittance estimate: every user of
  // PathTracer (the surface caches' record samples, sensors) then sees the smoke. Without media none
  // of that code runs.
  explicit PathTracer(const Scene& scene, const RayTracer& tracer, float time = 0.0f);
  // Spectral radiance arriving at ray.o along -ray.d (emission seen directly included), unbiased.
  // ray.d must be unit length. `rays` is incremented by the number of rays cast. Optionally returns
  // the first hit (*hit_anything = false when the ray escaped).
  Spectrum Li(const Ray& ray, Sampler& sampler, uint64_t* rays) const { return Li(ray, sampler, rays, PathStart{}); }
  Spectrum Li(const Ray& ray, Sampler& sampler, uint64_t* rays, const PathStart& start,
             SurfaceHit* first_hit = nullptr, bool* hit_anything = nullptr) const;
  // Spectral irradiance at surface point p with unit normal n (W m^-2 nm^-1), one sample:
  // NEE + pi * Li(cosine-sampled direction), MIS between them. p may lie on a surface (the ray
  // origins are offset along n).
  Spectrum irradianceSample(const Vec3& p, const Vec3& n, Sampler& sampler, uint64_t* rays) const {
    return irradianceSampleInfo(p, n, sampler, rays).total();
  }
  IrradianceSampleInfo irradianceSampleInfo(const Vec3& p, const Vec3& n, Sampler& sampler, uint64_t* rays) const;
  // Direct irradiance at (p, n) by light sampling alone (no MIS; one light sample, visibility
  // tested): unbiased for every light kind. Uses 3 sampler dimensions.
  Spectrum directIrradiance(const Vec3& p, const Vec3& n, Sampler& sampler, uint64_t* rays) const {
    return estimateDirect(p, n, sampler, rays, false);
  }
  const LightSampler& lightSampler() const { return lights_; }
  const RayTracer& tracer() const { return tracer_; }
  float time() const { return time_; }
  bool hasMedia() const { return vol_ != nullptr; }

 private:
  // One NEE sample at p (n facing the receiving side): E_s * V * (MIS weight if `mis`).
  Spectrum estimateDirect(const Vec3& p, const Vec3& n, Sampler& sampler, uint64_t* rays, bool mis) const;
  // The light sample and shadow ray of estimateDirect, without media or MIS: true when the sample
  // is unoccluded, E_s = *ls->spectrum * ls->scale (Li folds that into its own per-band loop).
  // *sample_key (if asked for) keys estimateDirect's transmittance stream by the sample's numbers.
  // o = offsetRayOrigin(p, n), the shadow ray's origin (the caller's vertex shares it).
  bool sampleDirectScaled(const Vec3& p, const Vec3& n, const Vec3& o, Sampler& sampler, uint64_t* rays,
                          ScaledLightSample* ls, uint64_t* sample_key = nullptr) const;
  const Scene& scene_;
  const RayTracer& tracer_;
  LightSampler lights_;
  float time_ = 0.0f;
  std::shared_ptr<const VolPathTracer> vol_;  // set iff scene.media is non-empty
};

// Cosine-weighted direction on the hemisphere around +z (Malley's method on Shirley & Chiu's
// concentric disk mapping); pdf = cos(theta) / pi.
Vec3 sampleCosineHemisphere(Vec2 u);
inline float powerHeuristic(float pa, float pb) {
  const float a = pa * pa, b = pb * pb;
  return a + b > 0 ? a / (a + b) : 0.0f;
}

// Renders camera.width x camera.height pixels, settings.spp samples each (box filter over the
// pixel), TBB over 16x16 tiles in a task_arena of settings.threads. Non-finite samples are dropped
// (counted in stats->nonfinite_rejected; the pixel still divides by spp).
Image renderPathTraced(const Scene& scene, const RayTracer& tracer, const Camera& camera,
                       const RenderSettings& settings, RenderStats* stats,
                       const ProgressCallback& progress = {});

}  // namespace smokevis
