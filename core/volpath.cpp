#include "core/volpath.h"

#include "core/tile_renderer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <array>
#include <atomic>
#include <chrono>
#include <mutex>

#include "core/sampler.h"

namespace smokevis {

namespace {
constexpr float kMaxSurvival = 0.99f;

TrackingRng trackingRng(Sampler& sampler, uint32_t depth) {
  const Vec2 s = sampler.get2D();
  const uint64_t a = uint64_t(s.x * 16777216.0f), b = uint64_t(s.y * 16777216.0f);
  return TrackingRng(mixBits((a << 24) ^ b ^ (uint64_t(depth) << 48)), mixBits(sampler.sampleIndex() + 0x51ull));
}
}  // namespace

VolPathTracer::VolPathTracer(const Scene& scene, const RayTracer& tracer, float time, int max_volume_scatterings)
    : scene_(scene), tracer_(tracer), lights_(scene), time_(time), max_volume_scatterings_(max_volume_scatterings) {}

bool VolPathTracer::sampleLight(const Vec3& p, const Vec3& n, float u_select, Vec2 u, TrackingRng& rng,
                                uint64_t* rays, LightSample* ls, Spectrum* Tr) const {
  if (!lights_.sample(p, n, u_select, u, ls)) return false;
  const bool surface = !(n.x == 0 && n.y == 0 && n.z == 0);
  const Vec3 o = surface ? offsetRayOrigin(p, n) : p;
  ++*rays;
  const bool vis = ls->infinite ? !tracer_.occluded(Ray{o, ls->wi, kInfinity}) : tracer_.visible(o, ls->target);
  if (!vis) return false;
  const Vec3 end = ls->infinite ? o + ls->wi * (2.0f * length(scene_.bounds().diagonal()) +
                                                distance(o, scene_.bounds().center()) + 1.0f)
                                : ls->target;
  *Tr = transmittance(scene_.media, o, end, time_, rng);
  return !Tr->isBlack();
}

Spectrum VolPathTracer::Li(const Ray& camera_ray, Sampler& sampler, uint64_t* rays, const PathStart& start,
                           VolPathFirst* first) const {
  Spectrum L(0.0f), beta(1.0f);
  Ray ray = camera_ray;
  float prev_pdf = start.prev_pdf;  // solid-angle pdf of the direction of `ray` (0: camera / none)
  const uint32_t dim0 = sampler.dimension();
  int scatterings = 0;
  for (uint32_t depth = 0;; ++depth) {
    sampler.setDimension(dim0 + kDimsPerBounce * depth);
    const float u_select = sampler.get1D();
    const Vec2 u_light = sampler.get2D();
    const Vec2 u_dir = sampler.get2D();
    const float u_rr = sampler.get1D();
    TrackingRng rng = trackingRng(sampler, depth);

    SurfaceHit hit;
    ++*rays;
    const bool has_hit = tracer_.intersect(ray, &hit);
    const MediumEvent ev = sampleFreeFlight(scene_.media, ray, has_hit ? hit.t : kInfinity, time_, rng, beta, L);
    if (depth == 0 && first) {
      *first = VolPathFirst{};
      first->has_hit = has_hit;
      if (has_hit) first->hit = hit;
      if (ev.kind == MediumEvent::Scattered) {
        first->kind = VolPathFirst::Medium;
        first->p = ev.p;
        first->t = ev.t;
      } else if (ev.kind == MediumEvent::Escaped && has_hit) {
        first->kind = VolPathFirst::Surface;
        first->p = hit.p;
        first->t = hit.t;
      }
    }
    if (ev.kind == MediumEvent::Absorbed) break;

    if (ev.kind == MediumEvent::Scattered) {
      const float g = ev.medium->g();
      const bool last = max_volume_scatterings_ >= 0 && ++scatterings >= max_volume_scatterings_;
      // NEE from the volume point: f = phase, E_s = L_e / p_omega (no receiver cosine).
      LightSample ls;
      Spectrum Tr;
      if (sampleLight(ev.p, Vec3(0, 0, 0), u_select, u_light, rng, rays, &ls, &Tr)) {
        const float ph = henyeyGreenstein(dot(ray.d, ls.wi), g);
        const float w = ls.delta || last ? 1.0f : powerHeuristic(ls.pdf, ph);
        L += beta * ls.E * Tr * (ph * w);
      }
      if (last) break;
      float pdf = 0;
      const Vec3 wi = sampleHenyeyGreenstein(ray.d, g, u_dir.x, u_dir.y, &pdf);
      if (!(pdf > 0)) break;
      prev_pdf = pdf;  // phase / pdf = 1: beta unchanged
      ray = Ray{ev.p, wi, kInfinity};
    } else {
      if (!has_hit) break;  // no environment light
      const Vec3 wo = -ray.d;
      if (hit.light >= 0) {
        const Spectrum Le = areaRadiance(scene_.lights[hit.light], hit.ng, wo);
        if (depth == 0 && first) first->Le = beta * Le;
        if (!Le.isBlack() && (depth > 0 || start.first_emission)) {
          float w = 1.0f;
          if (prev_pdf > 0) w = powerHeuristic(prev_pdf, lights_.pdfSolidAngle(hit.tri, hit.t, std::fabs(dot(hit.ng, wo))));
          L += beta * Le * w;
        }
      }
      if (hit.material >= scene_.materials.size()) break;
      const Spectrum& rho = scene_.materials[hit.material].reflectance;
      if (rho.isBlack()) break;
      const Vec3 n = dot(hit.ng, wo) >= 0.0f ? hit.ng : -hit.ng;
      LightSample ls;
      Spectrum Tr;
      if (sampleLight(hit.p, n, u_select, u_light, rng, rays, &ls, &Tr)) {
        const float w = ls.delta ? 1.0f : powerHeuristic(ls.pdf, dot(n, ls.wi) * kInvPi);
        L += beta * rho * ls.E * Tr * (w * kInvPi);
      }
      const Vec3 wl = sampleCosineHemisphere(u_dir);
      if (!(wl.z > 0.0f)) break;
      prev_pdf = wl.z * kInvPi;
      beta *= rho;
      ray = Ray{offsetRayOrigin(hit.p, n), Frame::fromZ(n).fromLocal(wl), kInfinity};
    }
    // Russian roulette (no maximum depth).
    if (depth >= 1) {
      const float q = std::min(beta.maxValue(), kMaxSurvival);
      if (!(u_rr < q)) break;
      beta /= q;
    }
    if (beta.isBlack()) break;
  }
  return L;
}

Spectrum VolPathTracer::irradianceSample(const Vec3& p, const Vec3& n, Sampler& sampler, uint64_t* rays) const {
  const uint32_t dim0 = sampler.dimension();
  const float u_select = sampler.get1D();
  const Vec2 u_light = sampler.get2D();
  const Vec2 u_dir = sampler.get2D();
  TrackingRng rng = trackingRng(sampler, 0x7fffu);
  Spectrum E(0.0f);
  LightSample ls;
  Spectrum Tr;
  if (sampleLight(p, n, u_select, u_light, rng, rays, &ls, &Tr))
    E += ls.E * Tr * (ls.delta ? 1.0f : powerHeuristic(ls.pdf, dot(n, ls.wi) * kInvPi));
  const Vec3 wl = sampleCosineHemisphere(u_dir);
  if (!(wl.z > 0.0f)) return E;
  sampler.setDimension(dim0 + kDimsPerBounce);
  const Ray ray{offsetRayOrigin(p, n), Frame::fromZ(n).fromLocal(wl), kInfinity};
  return E + Li(ray, sampler, rays, wl.z * kInvPi) * kPi;
}

Image renderVolPathTraced(const Scene& scene, const RayTracer& tracer, const Camera& camera,
                          const RenderSettings& settings, RenderStats* stats, const ProgressCallback& progress) {
  return renderTiles(VolPathTracer(scene, tracer, settings.time), camera, settings, stats, progress);
}

}  // namespace smokevis
