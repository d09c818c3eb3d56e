#include "core/integrator.h"

#include "core/tile_renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <array>
#include <atomic>
#include <chrono>
#include <mutex>

#include "core/sampler.h"
#include "core/volpath.h"

namespace smokevis {

namespace {
constexpr float kMaxSurvival = 0.99f;
}

namespace {
// sin and cos of x for |x| <= pi/4 (no range reduction needed there): the minimax polynomials of
// Cephes' sinf/cosf (S. Moshier), error about 1 ulp; inline and branch-free, where the libm sincosf
// call was a visible part of a path vertex.
inline void sinCosQuarterPi(float x, float* s, float* c) {
  const float z = x * x;
  *s = x + x * z * (-1.6666654611e-1f + z * (8.3321608736e-3f + z * -1.9515295891e-4f));
  *c = 1.0f - 0.5f * z + z * z * (4.166664568298827e-2f + z * (-1.388731625493765e-3f + z * 2.443315711809948e-5f));
}
}  // namespace

Vec3 sampleCosineHemisphere(Vec2 u) {
  // Concentric mapping of [0,1)^2 to the unit disk (Shirley & Chiu 1997), lifted to the hemisphere.
  const float a = 2.0f * u.x - 1.0f, b = 2.0f * u.y - 1.0f;
  if (a == 0.0f && b == 0.0f) return {0, 0, 1};
  // Wedge |a| > |b|: r = a, phi = q = (pi/4) (b/a), (x, y) = r (cos q, sin q); else r = b,
  // phi = pi/2 - q with q = (pi/4) (a/b), (x, y) = r (sin q, cos q). Operands selected first, one
  // division, |q| <= pi/4 (no data-dependent branch, which mispredicted half the time).
  const bool wedge_a = std::fabs(a) > std::fabs(b);
  const float r = wedge_a ? a : b, q = (kPi / 4.0f) * ((wedge_a ? b : a) / r);
  float sq, cq;
  sinCosQuarterPi(q, &sq, &cq);
  const float x = r * (wedge_a ? cq : sq), y = r * (wedge_a ? sq : cq);
  return {x, y, std::sqrt(std::max(0.0f, 1.0f - x * x - y * y))};
}

PathTracer::PathTracer(const Scene& scene, const RayTracer& tracer, float time)
    : scene_(scene), tracer_(tracer), lights_(scene), time_(time) {
  if (!scene.media.empty()) vol_ = std::make_shared<const VolPathTracer>(scene, tracer, time);
}

bool PathTracer::sampleDirectScaled(const Vec3& p, const Vec3& n, const Vec3& o, Sampler& sampler, uint64_t* rays,
                                    ScaledLightSample* ls, uint64_t* sample_key) const {
  const float u_select = sampler.get1D();
  const Vec2 u = sampler.get2D();
  if (!lights_.sampleScaled(p, n, u_select, u, ls)) return false;
  ++*rays;
  if (ls->infinite ? tracer_.occluded(Ray{o, ls->wi, kInfinity}) : !tracer_.visible(o, ls->target)) return false;
  if (sample_key)
    *sample_key = mixBits((uint64_t(u_select * 16777216.0f) << 40) ^ (uint64_t(u.x * 16777216.0f) << 20) ^
                          uint64_t(u.y * 16777216.0f));
  return true;
}

Spectrum PathTracer::estimateDirect(const Vec3& p, const Vec3& n, Sampler& sampler, uint64_t* rays, bool mis) const {
  ScaledLightSample ls;
  uint64_t key = 0;
  const Vec3 o = offsetRayOrigin(p, n);
  if (!sampleDirectScaled(p, n, o, sampler, rays, &ls, vol_ ? &key : nullptr)) return Spectrum(0.0f);
  Spectrum E = *ls.spectrum * ls.scale;
  if (vol_) {  // smoke: unbiased transmittance (tracking stream keyed by this sample's numbers)
    const Vec3 end = ls.infinite ? o + ls.wi * (2.0f * length(scene_.bounds().diagonal()) +
                                                distance(o, scene_.bounds().center()) + 1.0f)
                                 : ls.target;
    TrackingRng rng(key, 0x7472ull);
    E *= transmittance(scene_.media, o, end, time_, rng);
  }
  if (mis && !ls.delta) return E * powerHeuristic(ls.pdf, dot(n, ls.wi) * kInvPi);
  return E;
}

Spectrum PathTracer::Li(const Ray& camera_ray, Sampler& sampler, uint64_t* rays, const PathStart& start,
                        SurfaceHit* first_hit, bool* hit_anything) const {
  if (hit_anything) *hit_anything = false;
  if (vol_) {
    VolPathFirst f;
    const Spectrum L = vol_->Li(camera_ray, sampler, rays, start, (first_hit || hit_anything) ? &f : nullptr);
    if (hit_anything) *hit_anything = f.has_hit;
    if (first_hit && f.has_hit) *first_hit = f.hit;
    return L;
  }
  Spectrum L(0.0f), beta(1.0f);
  Ray ray = camera_ray;
  float prev_pdf = start.prev_pdf;  // solid-angle pdf of the BSDF sample that made `ray` (0: none)
  bool count_emission = start.first_emission;
  const uint32_t dim0 = sampler.dimension();
  for (uint32_t depth = 0;; ++depth) {
    sampler.setDimension(dim0 + kDimsPerBounce * depth);
    SurfaceHit hit;
    ++*rays;
    if (!tracer_.intersect(ray, &hit)) break;  // no environment light: escaping paths carry nothing
    if (depth == 0) {
      if (first_hit) *first_hit = hit;
      if (hit_anything) *hit_anything = true;
    }
    const Vec3 wo = -ray.d;

    // The per-band products below are written out in one loop each, in the order of the Spectrum
    // expressions they replace (L += beta * Le * w, L += beta * rho * E * w * kInvPi with
    // E = spectrum * scale): the same numbers, without 41-band temporaries.

    // Emission reached by the BSDF sample (MIS-weighted against the NEE done at the previous vertex).
    if (hit.light >= 0 && count_emission) {
      const Light& light = scene_.lights[hit.light];
      const float c = dot(hit.ng, wo);  // areaRadiance(light, hit.ng, wo): front side, or both
      const Spectrum& Le = light.spectrum;
      if ((c > 0.0f || (light.two_sided && c < 0.0f)) && !Le.isBlack()) {
        float w = 1.0f;
        if (prev_pdf > 0) w = powerHeuristic(prev_pdf, lights_.pdfSolidAngle(hit.tri, hit.t, std::fabs(dot(hit.ng, wo))));
        for (int b = 0; b < kSpectrumBands; ++b) L[b] += (beta[b] * Le[b]) * w;
      }
    }
    count_emission = true;

    if (hit.material >= scene_.materials.size()) break;
    const Spectrum& rho = scene_.materials[hit.material].reflectance;
    if (rho.isBlack()) break;
    const Vec3 n = dot(hit.ng, wo) >= 0.0f ? hit.ng : -hit.ng;  // two-sided Lambertian
    const Vec3 o = offsetRayOrigin(hit.p, n);  // origin of the shadow ray and of the continuation

    // Next-event estimation: f * E_s with f = rho / pi (nothing to add when the sample failed or
    // is occluded: L + 0 = L).
    {
      ScaledLightSample ls;
      if (sampleDirectScaled(hit.p, n, o, sampler, rays, &ls)) {
        const float w = ls.delta ? 1.0f : powerHeuristic(ls.pdf, dot(n, ls.wi) * kInvPi);
        const Spectrum& S = *ls.spectrum;
        for (int b = 0; b < kSpectrumBands; ++b) L[b] += ((beta[b] * rho[b]) * ((S[b] * ls.scale) * w)) * kInvPi;
      }
    }

    // Cosine-weighted continuation: f cos / pdf = rho.
    const Vec3 wl = sampleCosineHemisphere(sampler.get2D());
    if (!(wl.z > 0.0f)) break;
    prev_pdf = wl.z * kInvPi;
    beta *= rho;

    // Russian roulette (no maximum depth).
    const float u_rr = sampler.get1D();
    if (depth >= 1) {
      const float q = std::min(beta.maxValue(), kMaxSurvival);
      if (!(u_rr < q)) break;
      beta *= 1.0f / q;  // one division, not one per band
    }
    ray = Ray{o, Frame::fromZ(n).fromLocal(wl), kInfinity};
  }
  return L;
}

IrradianceSampleInfo PathTracer::irradianceSampleInfo(const Vec3& p, const Vec3& n, Sampler& sampler,
                                                      uint64_t* rays) const {
  IrradianceSampleInfo s;
  const uint32_t dim0 = sampler.dimension();
  s.nee = estimateDirect(p, n, sampler, rays, true);
  sampler.setDimension(dim0 + 3);
  const Vec3 wl = sampleCosineHemisphere(sampler.get2D());
  if (!(wl.z > 0.0f)) return s;
  s.wi = Frame::fromZ(n).fromLocal(wl);
  sampler.setDimension(dim0 + kDimsPerBounce);
  const Ray ray{offsetRayOrigin(p, n), s.wi, kInfinity};
  SurfaceHit hit;
  bool any = false;
  s.cosine = Li(ray, sampler, rays, PathStart{wl.z * kInvPi, true}, &hit, &any) * kPi;
  if (any) {
    s.distance = hit.t;
    s.hit_p = hit.p;
  }
  return s;
}

Image renderPathTraced(const Scene& scene, const RayTracer& tracer, const Camera& camera,
                       const RenderSettings& settings, RenderStats* stats, const ProgressCallback& progress) {
  if (!scene.media.empty()) return renderVolPathTraced(scene, tracer, camera, settings, stats, progress);  // smoke
  return renderTiles(PathTracer(scene, tracer), camera, settings, stats, progress);
}

}  // namespace smokevis
