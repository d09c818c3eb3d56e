#pragma once
// The reference: an unbiased spectral unidirectional path tracer (whole 41-band spectrum per path;
// directions do not depend on wavelength for Lambertian surfaces), next-event estimation with
// multiple importance sampling for emitters, Russian roulette with no maximum depth.
#include <cstdint>
#include <functional>
#include <string>

#include "core/film.h"
#include "core/geometry.h"
#include "core/scene.h"

namespace smokevis {

class Sampler;  // core/sampler.h

struct RenderSettings {
  int spp = 16;
  uint64_t seed = 0;
  int threads = 0;    // 0 = all cores (TBB default)
  float time = 0.0f;  // simulation time (s), selects/blends smoke keyframes
};

struct RenderStats {
  double wall_seconds = 0;
  uint64_t rays = 0;
  uint64_t nonfinite_rejected = 0;
};

// Called from time to time with the fraction done; return false to cancel (render returns early).
using ProgressCallback = std::function<bool(double fraction)>;

class PathTracer {
 public:
  PathTracer(const Scene& scene, const RayTracer& tracer);
  // Spectral radiance arriving at ray.o along -ray.d (emission seen directly included), unbiased.
  // `rays` is incremented by the number of rays cast.
  Spectrum Li(const Ray& ray, Sampler& sampler, uint64_t* rays) const;
  // Spectral irradiance at surface point p with unit normal n (W m^-2 nm^-1), one sample.
  Spectrum irradianceSample(const Vec3& p, const Vec3& n, Sampler& sampler, uint64_t* rays) const;

 private:
  const Scene& scene_;
  const RayTracer& tracer_;
  // light sampling state lives in core/light_sampler.h
};

Image renderPathTraced(const Scene& scene, const RayTracer& tracer, const Camera& camera,
                       const RenderSettings& settings, RenderStats* stats,
                       const ProgressCallback& progress = {});

}  // namespace smokevis
