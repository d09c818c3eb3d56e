#include "cache/volume_cache.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "cache/cache_common.h"  // cameraSampleRay
#include "cache/fill_loop.h"  // fillChunkSize
#include "cache/record_sampling.h"  // kAxisHarmonicCap
#include "core/sampler.h"
#include "core/tile_renderer.h"

namespace smokevis {

namespace {

constexpr float kIndexGrow = 2.0f;  // index boxes cover the zones grown x2 (render's second try)
// [choice] Camera-ray transmittance below which the medium is not looked at (placement and render):
// what lies behind contributes at most 1e-6 x its in-scattered radiance. Dense smoke (FDS corridor,
// sigma_t 8-10 /m) reaches it within 1.5 m of a 10 m segment.
constexpr float kNegligibleT = 1e-6f;

Bounds3 grownBox(const Bounds3& b, const Vec3& p, float g) {
  Bounds3 r;
  r.lo = p + (b.lo - p) * g;
  r.hi = p + (b.hi - p) * g;
  return r;
}

float luminanceOf(const Spectrum& s) { return float(photometric(s)); }

Vec3 uniformSphere(float u1, float u2) {
  const float z = 1.0f - 2.0f * u1;
  const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
  const float phi = 2.0f * kPi * u2;
  return {r * std::cos(phi), r * std::sin(phi), z};
}

// Transmittance exp(−∫σ_t) from a to b by a deterministic march (core/media.h opticalDepth); the
// step is in voxels of each medium's grid.
Spectrum tauDet(const MediaList& media, const Vec3& a, const Vec3& b, float time, float step_voxels = 0.5f) {
  if (media.empty()) return Spectrum(1.0f);
  return exp(opticalDepth(media, a, b, time, step_voxels) * -1.0f);
}

// Unit normal of the emitting triangle of area light `l` nearest to point y (on the light).
Vec3 emitterNormal(const Scene& scene, const Light& l, const Vec3& y, const Vec3& towards) {
  float best = kInfinity;
  Vec3 n(0, 0, 1);
  const uint32_t end = l.tri_begin + std::min<uint32_t>(l.tri_count, 4096);
  for (uint32_t t = l.tri_begin; t < end; ++t) {
    const Vec3 g = normalize(scene.mesh.geometricNormal(t));
    const float d = std::fabs(dot(g, y - scene.mesh.positions[scene.mesh.triangles[t].v[0]]));
    if (d < best) {
      best = d;
      n = g;
    }
  }
  return dot(n, towards - y) >= 0 ? n : -n;
}

// Equivalent source with what its evaluation needs.
struct EqSource {
  VolumeSource s;
  Vec3 normal;          // Lambertian emitter normal (area light samples); zero = isotropic
  Vec3 target;          // shadow-ray end (direct sources); directional: far point along pos
  float far = 0;        // directional: distance to `target`
  bool visibility = false;  // test V at P
  // Sources stored as I = L d^2 / tau(x_R, x_i): tau(x_R, x_i), so that the re-estimate at P,
  // I tau(x_i, P), can be bounded (below); zero = not such a source.
  Spectrum tau_ref{0.0f};
  // A weak source (freezeWeakTransmittance): its transmittance at P is its value from x_R, tau_x,
  // times exp(-sigma_t(x_R) (|x_i - P| - |x_i - x_R|)) for the change of the path's length (no
  // optical-depth march); geometry and visibility are still re-evaluated.
  bool freeze_tau = false;
  Spectrum tau_x{1.0f};
  float d_x = 0;  // |x_i - x_R|
};

// [choice] docs/method.md: the re-estimate of an indirect source at P multiplies its value at x_R by
// tau(x_i, P) / tau(x_R, x_i), a ratio that is exp(optical-depth difference) and explodes where the
// smoke is dense (FDS soot: tau down to 1e-20, ratios up to 1e20 over one zone). It is bounded by
// kMaxTauRatio per band: a source never counts more than this many times its value at x_R
// (times the geometric 1/d^2 change).
constexpr float kMaxTauRatio = 4.0f;

// [choice] docs/method.md "near field": volume-indirect sources within h of P count as a uniform
// emitting ball of radius h around P (weight 3 (1 - e^{-sigma h}) / (sigma h^3) instead of
// tau(x_i,P)/|x_i - P|^2, with the same kMaxTauRatio bound), h = kNearFieldSpacing x the mean
// spacing of the record's first scattering events near P (computeRecord). The point-source
// re-estimate is unbiased but of infinite variance there (the integral of 1/|x_i - P|^4 over the
// sources near P diverges): its typical value, the one the axis fit sees, is 5-8 % low (the
// mean right) 0.5 m away in the white furnace. The ball's variance is finite and its expectation exact for an
// emission linear over the ball.
constexpr float kNearFieldSpacing = 1.0f;


// [choice] docs/method.md "Frozen transmittance of weak sources": the sources that together make
// less than this share of the record's fluence at x_R (the weakest first) keep their transmittance
// from x_R in the re-estimates at P, corrected to first order for the change of the path's length
// (extinction at x_R). The optical-depth marches of the re-estimates were ~90 % of a
// volume record's cost in heterogeneous smoke, and most of the ~300-600 sources (sphere samples'
// surface and volume hits) each carry a fraction of a percent of the fluence.
constexpr float kFrozenTauShare = 0.05f;

// [choice] docs/method.md "Placement": the probe's transmittance to its light samples is marched
// in steps of 2 voxels, not half a voxel. The probe only ranks a fill ray's steps (and is floored);
// its marches were most of the volume fill at one fill ray per pixel.
constexpr float kProbeStepVoxels = 2.0f;

struct SourceSet {
  std::vector<EqSource> src;
  Spectrum frozen{0.0f};  // volume-indirect fluence held at its value at x_R (see computeRecord)
  Spectrum sigma_x{0.0f};  // sigma_t at x_R (freezeWeakTransmittance)
  // Fluence at P of one source: h the near-field radius and k_near its ball's factor (h = 0: none,
  // evaluate() below).
  Spectrum one(const EqSource& e, const Scene& scene, const RayTracer& tracer, const MediaList& media, float time,
               const Vec3& P, uint64_t* rays, float h, float k_near) const {
    if (h > 0 && e.s.kind == VolumeSourceKind::VolumeIndirect && lengthSquared(e.s.pos - P) < h * h) {
      Spectrum t(1.0f);  // the ball's attenuation is in k_near; the ratio bound below holds here too
      if (!e.tau_ref.isBlack())
        for (int b = 0; b < kSpectrumBands; ++b) t[b] = std::min(1.0f, kMaxTauRatio * e.tau_ref[b]);
      return e.s.I * t * k_near;
    }
    const bool freeze = e.freeze_tau;
    if (e.s.directional) {
      const Vec3 far = P + e.s.pos * e.far;
      if (e.visibility) {
        ++*rays;
        if (!tracer.visible(P, far)) return Spectrum(0.0f);
      }
      return e.s.I * (freeze ? e.tau_x : tauDet(media, P, far, time));
    }
    const Vec3 d = e.s.pos - P;
    const float r2 = dot(d, d);
    if (!(r2 > 1e-12f)) return Spectrum(0.0f);
    const float r = std::sqrt(r2);
    float g = 1.0f / r2;
    Spectrum I = e.s.I;
    if (e.s.light >= 0 && e.normal.x == 0 && e.normal.y == 0 && e.normal.z == 0) {
      const Light& l = scene.lights[e.s.light];
      if (l.kind == LightKind::Point || l.kind == LightKind::Spot) I = I * intensityToward(l, d * (-1.0f / r));
    } else if (e.normal.x != 0 || e.normal.y != 0 || e.normal.z != 0) {
      const float c = dot(e.normal, d * (-1.0f / r));
      if (c <= 0) return Spectrum(0.0f);
      g *= c;
    }
    if (e.visibility) {
      ++*rays;
      if (!tracer.visible(P, e.target)) return Spectrum(0.0f);
    }
    Spectrum t = freeze ? e.tau_x : tauDet(media, P, e.s.pos, time);
    if (freeze) {  // the path's length changed by r - d_x, through the medium at x_R
      const Spectrum c = exp(sigma_x * -(r - e.d_x));  // the vectorised exp (core/spectrum.cpp)
      for (int b = 0; b < kSpectrumBands; ++b) t[b] = std::min(1.0f, t[b] * c[b]);
    }
    if (!e.tau_ref.isBlack())
      for (int b = 0; b < kSpectrumBands; ++b) t[b] = std::min(t[b], kMaxTauRatio * e.tau_ref[b]);
    return I * t * g;
  }
  // h > 0: the near-field radius for volume-indirect sources, sigma the extinction at P.
  Spectrum evaluate(const Scene& scene, const RayTracer& tracer, const MediaList& media, float time, const Vec3& P,
                    uint64_t* rays, float h = 0, float sigma = 0) const {
    Spectrum phi = frozen;
    const float sh = sigma * h;
    const float k_near = h > 0 ? (sh > 1e-4f ? 3.0f * -std::expm1(-sh) / (sh * h * h) : 3.0f / (h * h)) : 0.0f;
    for (const EqSource& e : src) phi += one(e, scene, tracer, media, time, P, rays, h, k_near);
    return phi;
  }
  // Marks the weakest sources, together under kFrozenTauShare of the fluence at x, freeze_tau, with
  // tau_x = their transmittance from x. Only in heterogeneous media (elsewhere tau is analytic).
  void freezeWeakTransmittance(const Scene& scene, const RayTracer& tracer, const MediaList& media, float time,
                               const Vec3& x, uint64_t* rays) {
    bool heterogeneous = false;
    for (const auto& m : media) heterogeneous |= !m->isHomogeneous();
    if (!heterogeneous || src.empty()) return;
    // Every source's transmittance from x, marched once. At P = x the frozen value is exactly the
    // marched one (r = d_x), so the ranking evaluates the sources frozen.
    for (EqSource& e : src) {
      e.tau_x = e.s.directional ? tauDet(media, x, x + e.s.pos * e.far, time) : tauDet(media, x, e.s.pos, time);
      e.d_x = distance(e.s.pos, x);
      e.freeze_tau = true;
    }
    std::vector<std::pair<float, uint32_t>> v(src.size());
    double total = 0;
    for (size_t i = 0; i < src.size(); ++i) {
      const float y = luminanceOf(one(src[i], scene, tracer, media, time, x, rays, 0, 0));
      v[i] = {std::isfinite(y) ? y : kInfinity, uint32_t(i)};
      total += double(v[i].first);
    }
    for (EqSource& e : src) e.freeze_tau = false;
    if (!(total > 0) || !std::isfinite(total)) return;
    std::sort(v.begin(), v.end());  // weakest first; ties by index: deterministic
    double acc = 0;
    for (const auto& [y, i] : v) {
      acc += double(y);
      if (acc >= double(kFrozenTauShare) * total) break;
      src[i].freeze_tau = true;
    }
  }
};

// Single scattering along the ray x + t w, t in [0, t_end) (t_end: first surface, or where the ray
// leaves every medium): a light point c is drawn from x (core/light_sampler.h), the scattering
// point by equiangular sampling about c (Kulla & Fajardo, "Importance sampling techniques for path
// tracing in participating media", EGSR 2012), and light from that same point c is gathered there:
//   L_ss = T(x, p) sigma_s(p) ph L_e |cos_c| / (r^2 p_A(c)) V T(p, c) / pdf(t),
//   pdf(t) = D / ((th_b - th_a)(D^2 + (t - Delta)^2)),  Delta = (c - x).w,  D = |c - x - Delta w|,
// so the 1/r^2 of the light cancels against pdf(t) (a point light: I(dir)/(r^2 pmf); a directional
// light: t uniform on the segment). T deterministic (exp -opticalDepth). It is the light-sampling
// side of the power-heuristic MIS with phase sampling (weight from the light sampler's solid-angle
// pdf at p towards c; the emission that phase-sampled rays find keeps the complementary weight) and
// replaces the light sample at the tracer's free-flight scattering events (same expectation): in
// dense smoke the light scattered next to a luminaire (its glow, 1000x the fluence a record sees)
// was reached by free flight with probability e^-tau and then weighed 1/d^2 — a heavy tail that
// made FDS corridor records 0.02x to 100x off. The phase side keeps a (smaller) tail there: a
// free-flight event that lands near a luminaire and hits it. Returns 0 (*p_out unset) if nothing
// is sampled.
Spectrum singleScatterEquiangular(const VolumePathTracer& vpt, const Vec3& x, const Vec3& w, float t_hit,
                                  TrackingRng& rng, Vec3* p_out, uint64_t* rays) {
  const Scene& scene = vpt.scene();
  const MediaList& media = scene.media;
  const LightSampler& L = vpt.lights();
  if (media.empty() || L.empty()) return Spectrum(0.0f);
  const float u0 = rng.uniform(), u1 = rng.uniform(), u2 = rng.uniform(), ut = rng.uniform();
  const Ray ray{x, w, kInfinity};
  float t_end = t_hit;
  if (t_hit < 0) {
    SurfaceHit h;
    ++*rays;
    t_end = vpt.tracer().intersect(ray, &h) ? h.t : kInfinity;
  }
  if (!std::isfinite(t_end)) {
    t_end = 0;
    for (const auto& m : media) {
      float a, b;
      if (m->bounds().intersect(ray, &a, &b)) t_end = std::max(t_end, b);
    }
  }
  if (!(t_end > 0) || !std::isfinite(t_end)) return Spectrum(0.0f);
  LightSample lc;
  if (!L.sample(x, Vec3(0, 0, 0), u0, Vec2{u1, u2}, &lc)) return Spectrum(0.0f);
  const Light& light = scene.lights[lc.light];
  float t, pdf_t;
  if (lc.infinite) {
    t = ut * t_end;
    pdf_t = 1.0f / t_end;
  } else {
    const Vec3 c = lc.target;
    const float delta = dot(c - x, w);
    const float D = std::max(length(c - x - w * delta), 1e-6f * t_end);
    const float ta = std::atan2(-delta, D), tb = std::atan2(t_end - delta, D);
    if (!(tb > ta)) return Spectrum(0.0f);
    t = std::clamp(delta + D * std::tan(ta + ut * (tb - ta)), 0.0f, t_end);
    pdf_t = D / ((tb - ta) * (D * D + (t - delta) * (t - delta)));
  }
  if (!(pdf_t > 0) || !std::isfinite(pdf_t)) return Spectrum(0.0f);
  const Vec3 p = ray.at(t);
  Spectrum ss(0.0f);
  float g = 0;
  for (const auto& m : media)
    if (m->inside(p)) {
      ss += m->properties(p, vpt.time()).sigma_s;
      g = m->g();
    }
  if (ss.isBlack()) return Spectrum(0.0f);
  Spectrum E;  // light arriving at p from the light point, without T and V
  float pdf_light = 0;  // area lights: solid-angle pdf of light sampling at p towards c (MIS)
  Vec3 wi, target;
  if (lc.infinite) {
    wi = lc.wi;
    E = lc.E;
    target = p + lc.wi * distance(x, lc.target);
  } else {
    target = lc.target;
    const Vec3 d = target - p;
    const float r2 = dot(d, d);
    if (!(r2 > 1e-12f)) return Spectrum(0.0f);
    const float r = std::sqrt(r2);
    wi = d / r;
    if (lc.delta) {
      E = intensityToward(light, wi * -1.0f) * float(1.0 / (double(r2) * L.lightPmf(lc.light)));
    } else {
      // p_A from the sample's solid-angle pdf at x; the emitter normal faces x (x is lit by it)
      const Vec3 n = emitterNormal(scene, light, lc.target, x);
      const float cx = dot(n, lc.wi * -1.0f), cp = dot(n, wi * -1.0f);
      if (!(cx > 0)) return Spectrum(0.0f);
      if (cp <= 0 && !light.two_sided) return Spectrum(0.0f);
      const float pdf_a = lc.pdf * cx / (lc.distance * lc.distance);
      if (!(pdf_a > 0)) return Spectrum(0.0f);
      E = light.spectrum * (std::fabs(cp) / (r2 * pdf_a));
      pdf_light = pdf_a * r2 / std::max(std::fabs(cp), 1e-8f);
    }
  }
  ++*rays;
  if (!vpt.tracer().visible(p, target)) return Spectrum(0.0f);
  const float ph = g == 0.0f ? kInv4Pi : henyeyGreenstein(dot(w, wi), g);
  const float wl = pdf_light > 0 ? powerHeuristic(pdf_light, ph) : 1.0f;
  *p_out = p;
  return tauDet(media, x, p, vpt.time()) * ss * E * tauDet(media, p, target, vpt.time()) * (ph * wl / pdf_t);
}

}  // namespace

// ------------------------------------------------------------------------------------------------
VolumePathTracer::VolumePathTracer(const Scene& scene, const RayTracer& tracer, float time)
    : scene_(scene), tracer_(tracer), lights_(scene), time_(time) {}

Spectrum VolumePathTracer::Li(Ray ray, TrackingRng& rng, bool first_emission, FirstEvent* first,
                              uint64_t* rays, bool skip_first_nee) const {
  const MediaList& media = scene_.media;
  Spectrum L(0.0f), beta(1.0f);
  if (first) first->kind = FirstEvent::None;
  float phase_pdf = 0;  // > 0: the ray was phase-sampled at a medium vertex (MIS with its NEE)
  for (int depth = 0;; ++depth) {
    SurfaceHit h;
    ray.tmax = kInfinity;
    const bool hit = tracer_.intersect(ray, &h);
    ++*rays;
    const float tmax = hit ? h.t : kInfinity;
    MediumEvent ev;
    // The segment's single scattering by equiangular sampling (instead of a light sample at the
    // free-flight event below); the first segment's is left to the caller when skip_first_nee.
    if (!media.empty() && !(depth == 0 && skip_first_nee)) {
      Vec3 p_ss;
      L += beta * singleScatterEquiangular(*this, ray.o, ray.d, hit ? h.t : -1.0f, rng, &p_ss, rays);
    }
    if (!media.empty()) {
      Spectrum Lm(0.0f);
      ev = sampleFreeFlight(media, ray, tmax, time_, rng, beta, Lm);
      if (depth > 0 || first_emission) L += Lm;  // volume emission (counted like surface emission)
    }
    if (ev.kind == MediumEvent::Absorbed) break;
    if (ev.kind == MediumEvent::Scattered) {
      if (depth == 0 && first) {
        first->kind = FirstEvent::Medium;
        first->p = ev.p;
        first->t = ev.t;
      }
      const float g = ev.medium ? ev.medium->g() : 0.0f;
      Vec3 w;
      if (g == 0.0f) {
        w = uniformSphere(rng.uniform(), rng.uniform());
        phase_pdf = kInv4Pi;
      } else {
        w = sampleHenyeyGreenstein(ray.d, g, rng.uniform(), rng.uniform(), &phase_pdf);
      }
      ray = Ray{ev.p, w, kInfinity};
    } else {
      if (!hit) break;
      const Vec3 n = dot(h.ng, ray.d) < 0 ? h.ng : -h.ng;
      if (depth == 0 && first) {
        first->kind = FirstEvent::Surface;
        first->p = h.p;
        first->n = n;
        first->t = h.t;
      }
      if (h.light >= 0 && depth > 0 && phase_pdf > 0) {  // the phase-sampling side of the MIS
        const float pl = lights_.pdfSolidAngle(h.tri, h.t, std::fabs(dot(h.ng, ray.d)));
        L += beta * areaRadiance(scene_.lights[h.light], h.ng, ray.d * -1.0f) * powerHeuristic(phase_pdf, pl);
      }
      phase_pdf = 0;
      if (h.light >= 0 && depth == 0) {
        const Spectrum Le = beta * areaRadiance(scene_.lights[h.light], h.ng, ray.d * -1.0f);
        if (first_emission) L += Le;
        if (first) {
          first->Le = Le;
          first->tri = h.tri;
          first->cos_l = std::fabs(dot(h.ng, ray.d));
        }
      }
      const Spectrum& rho = scene_.materials[h.material].reflectance;
      if (rho.isBlack()) break;
      LightSample ls;
      if (lights_.sample(h.p, n, rng.uniform(), Vec2{rng.uniform(), rng.uniform()}, &ls)) {
        const Vec3 o = offsetRayOrigin(h.p, n);
        ++*rays;
        if (tracer_.visible(o, ls.target)) L += beta * rho * ls.E * tauDet(media, o, ls.target, time_) * kInvPi;
      }
      const Vec3 wl = sampleCosineHemisphere(Vec2{rng.uniform(), rng.uniform()});
      const Vec3 w = Frame::fromZ(n).fromLocal(wl);
      beta *= rho;
      ray = Ray{offsetRayOrigin(h.p, n), w, kInfinity};
    }
    if (depth >= 1) {
      const float q = std::min(beta.maxValue(), 0.99f);
      if (!(q > 0) || rng.uniform() >= q) break;
      beta /= q;
    }
  }
  return L;
}

// ------------------------------------------------------------------------------------------------
VolumeCache::VolumeCache(const Scene& scene, const RayTracer& tracer, const VolumeCacheParams& params)
    : scene_(scene), tracer_(tracer), params_(params), vpt_(scene, tracer, params.time) {
  const Bounds3 b = scene.bounds();
  Bounds3 all = b;
  for (const auto& m : scene.media) all.expand(m->bounds());
  const Vec3 d = all.empty() ? Vec3(1, 1, 1) : all.diagonal();
  extent_ = std::max({d.x, d.y, d.z, 1e-3f});
  rmin_ = params.rmin > 0 ? params.rmin : 0.005f * extent_;
  rmax_ = params.rmax > 0 ? params.rmax : 0.32f * extent_;
  // Render step ([choice] docs/method.md "Rendering"): extent / 200 when some medium is a grid (its
  // density varies on the voxels' scale). With homogeneous media only, nothing along the ray varies
  // faster than the records' interpolated fluence and the transmittance, so extent / 50, at most a
  // quarter of the densest medium's mean free path, never below extent / 200.
  render_step_ = extent_ / 200.0f;
  bool all_homogeneous = !scene.media.empty();
  float sigma_max = 0;
  for (const auto& med : scene.media) {
    if (!med->isHomogeneous()) all_homogeneous = false;
    sigma_max = std::max(sigma_max, med->homogeneousExtinction() * med->shapeMax());
  }
  if (all_homogeneous)
    render_step_ = std::max(render_step_, std::min(extent_ / 50.0f, sigma_max > 0 ? 0.25f / sigma_max : kInfinity));
  if (params.render_step > 0) render_step_ = params.render_step;
  Bounds3 world = all;
  if (world.empty()) {
    world.expand({-1, -1, -1});
    world.expand({1, 1, 1});
  }
  const float m = kIndexGrow * rmax_ * 1.1f + 1e-3f;
  world.lo = world.lo - Vec3{m, m, m};
  world.hi = world.hi + Vec3{m, m, m};
  index_.reset(world);
}

void VolumeCache::coefficients(const Vec3& p, Spectrum* sigma_s, Spectrum* sigma_t) const {
  *sigma_s = Spectrum(0.0f);
  *sigma_t = Spectrum(0.0f);
  for (const auto& m : scene_.media) {
    if (!m->inside(p)) continue;
    const MediumProperties mp = m->properties(p, params_.time);
    *sigma_s += mp.sigma_s;
    *sigma_t += mp.sigmaT();
  }
}

bool VolumeCache::computeRecord(const Vec3& x, uint64_t key, VolumeRecord* out, uint64_t* rays,
                                bool value_only) const {
  const MediaList& media = scene_.media;
  const float time = params_.time;
  TrackingRng rng(hashCombine(params_.seed ^ 0x564f4c5245434fULL, key), 3);
  SourceSet set;
  VolumeRecord R;
  R.p = x;
  Spectrum phi_direct(0.0f), phi_ind(0.0f);
  double lum_sum = 0, lum_sq = 0;
  int nsamp = 0;
  const int N = std::max(2, params_.record_samples);
  const int nz = std::max(1, int(std::lround(std::sqrt(N / 2.0)))), nphi = std::max(2, N / nz);
  const int nsphere = nz * nphi;
  // Direct sources.
  const LightSampler& ls_ = vpt_.lights();
  const int M = ls_.empty() ? 0 : std::max(1, params_.direct_samples);
  for (int i = 0; i < M; ++i) {
    const float us = (float(i) + rng.uniform()) / float(M);
    LightSample ls;
    if (!ls_.sample(x, Vec3(0, 0, 0), us, Vec2{rng.uniform(), rng.uniform()}, &ls)) continue;
    const Light& l = scene_.lights[ls.light];
    EqSource e;
    e.s.kind = VolumeSourceKind::Direct;
    e.s.light = ls.light;
    e.visibility = true;
    e.target = ls.target;
    if (l.kind == LightKind::Directional) {
      e.s.directional = true;
      e.s.pos = ls.wi;
      e.far = distance(x, ls.target);
      e.s.I = ls.E / float(M);
    } else if (ls.delta) {
      e.s.pos = l.position;
      e.s.I = Spectrum(float(1.0 / (double(M) * ls_.lightPmf(ls.light))));
    } else {
      e.s.pos = ls.target;
      e.normal = emitterNormal(scene_, l, ls.target, x);
      const float c = dot(e.normal, ls.wi * -1.0f);
      if (!(c > 1e-6f)) continue;
      // balance heuristic against the sphere directions (pdf 1/4pi each, N of them)
      const float wl = float(M) * ls.pdf / (float(M) * ls.pdf + float(nsphere) * kInv4Pi);
      e.s.I = ls.E * (wl * ls.distance * ls.distance / (c * float(M)));
    }
    set.src.push_back(e);
  }
  // Direct fluence at x from the sources themselves (same V tau as the fit uses).
  phi_direct = set.evaluate(scene_, tracer_, media, time, x, rays);
  // Indirect sources: stratified sphere directions.
  const int n = nsphere;
  const float w4pi = 4.0f * kPi / float(n);
  float min_hit[kVolumeAxes];
  for (float& m : min_hit) m = kInfinity;
  double inv_sum = 0;
  int hits = 0;
  float min_any = kInfinity;
  for (int j = 0; j < nz; ++j)
    for (int k = 0; k < nphi; ++k) {
      const Vec3 w = uniformSphere((float(j) + rng.uniform()) / float(nz), (float(k) + rng.uniform()) / float(nphi));
      FirstEvent fe;
      TrackingRng prng(hashCombine(hashCombine(params_.seed, key), uint64_t(j * nphi + k)), 5);
      const Spectrum L = vpt_.Li(Ray{x, w, kInfinity}, prng, false, &fe, rays, /*skip_first_nee=*/true);
      Vec3 p_ss;
      const Spectrum Lss = singleScatterEquiangular(vpt_, x, w, -1.0f, prng, &p_ss, rays);
      if (!L.isFinite() || !Lss.isFinite()) return false;
      const float y = luminanceOf(L + Lss) * w4pi;
      lum_sum += y;
      lum_sq += double(y) * y;
      ++nsamp;
      phi_ind += (L + Lss) * w4pi;
      // value_only: the sums above and the geometry below, no sources (they feed only the fits).
      if (!Lss.isBlack() && !value_only) {  // the single scattering: a volume-indirect source at its point
        if (!params_.volume_source_gradients) {
          set.frozen += Lss * w4pi;
        } else {
          EqSource e;
          e.s.kind = VolumeSourceKind::VolumeIndirect;
          e.s.pos = p_ss;
          const Spectrum tau = tauDet(media, x, p_ss, time);
          Spectrum I = Lss * (w4pi * lengthSquared(p_ss - x));
          for (int b = 0; b < kSpectrumBands; ++b) I[b] = tau[b] > 1e-20f ? I[b] / tau[b] : 0.0f;
          e.s.I = I;
          e.tau_ref = tau;
          set.src.push_back(e);
        }
      }
      if (fe.kind == FirstEvent::Surface) {
        // geometric axis limits: nearest axis of this direction
        int best = 0;
        float bd = -2;
        for (int a = 0; a < kVolumeAxes; ++a) {
          const float c = dot(volumeAxis(a), w);
          if (c > bd) {
            bd = c;
            best = a;
          }
        }
        min_hit[best] = std::min(min_hit[best], fe.t);
        min_any = std::min(min_any, fe.t);
        inv_sum += 1.0 / std::max(fe.t, 1e-4f);
        ++hits;
      }
      if (fe.kind == FirstEvent::Surface && !fe.Le.isBlack() && fe.cos_l > 1e-6f) {
        // emitter seen directly: MIS-weighted direct (Lambertian) source at the hit
        const float pl = ls_.pdfSolidAngle(fe.tri, fe.t, fe.cos_l);
        const float wb = float(n) * kInv4Pi / (float(n) * kInv4Pi + float(M) * pl);
        const Spectrum c = fe.Le * (w4pi * wb);
        phi_direct += c;
        if (value_only) continue;  // no sources (and nothing else is left for this direction)
        EqSource e;
        e.s.kind = VolumeSourceKind::Direct;
        e.s.light = -2;  // Lambertian emitter point, no light-profile re-evaluation
        e.normal = fe.n;
        e.s.pos = offsetRayOrigin(fe.p, fe.n);
        e.target = e.s.pos;
        e.visibility = true;
        const Spectrum tau = tauDet(media, x, e.s.pos, time);
        Spectrum I = c * (fe.t * fe.t / fe.cos_l);
        for (int b = 0; b < kSpectrumBands; ++b) I[b] = tau[b] > 1e-20f ? I[b] / tau[b] : 0.0f;
        e.s.I = I;
        e.tau_ref = tau;
        set.src.push_back(e);
      }
      if (value_only || fe.kind == FirstEvent::None || L.isBlack()) continue;
      EqSource e;
      e.s.kind = fe.kind == FirstEvent::Surface ? VolumeSourceKind::SurfaceIndirect : VolumeSourceKind::VolumeIndirect;
      if (e.s.kind == VolumeSourceKind::VolumeIndirect && !params_.volume_source_gradients) {
        set.frozen += L * w4pi;
        continue;
      }
      e.s.pos = fe.kind == FirstEvent::Surface ? offsetRayOrigin(fe.p, fe.n) : fe.p;
      const Spectrum tau = tauDet(media, x, e.s.pos, time);
      const float d2 = lengthSquared(e.s.pos - x);
      Spectrum I = L * (w4pi * d2);
      for (int b = 0; b < kSpectrumBands; ++b) I[b] = tau[b] > 1e-20f ? I[b] / tau[b] : 0.0f;
      e.s.I = I;
      e.tau_ref = tau;
      set.src.push_back(e);
    }
  R.phi = phi_direct + phi_ind;
  {
    const double mean = lum_sum / std::max(nsamp, 1);
    const double var = std::max(0.0, lum_sq / std::max(nsamp, 1) - mean * mean) / std::max(nsamp - 1, 1);
    const double tot = luminanceOf(R.phi);
    R.phi_stderr_rel = tot > 0 ? float(std::sqrt(var) * nsamp / tot) : 0.0f;
  }
  if (value_only) {  // phi only: no zone, no gradients (see the header)
    for (int a = 0; a < kVolumeAxes; ++a) {
      R.len[a] = rmin_;
      R.G1[a] = R.G2[a] = Spectrum(0.0f);
    }
    if (!R.isFinite()) return false;
    *out = R;
    return true;
  }
  {
    Spectrum ss;
    coefficients(x, &ss, &set.sigma_x);
  }
  set.freezeWeakTransmittance(scene_, tracer_, media, time, x, rays);
  // Axis lengths: nearest surface along the axis, and the sphere samples' hits around it, at most
  // kAxisHarmonicCap x the harmonic mean R = n / sum_i 1/d_i of the sphere samples' surface
  // distances (infinite when none hits; [choice] docs/method.md "Axis lengths"). The harmonic
  // spheres below use the same R.
  const float r_harmonic = hits > 0 ? float(hits / inv_sum) : kInfinity;
  float init[kVolumeAxes];
  for (int a = 0; a < kVolumeAxes; ++a) {
    SurfaceHit h;
    float l = std::min(rmax_, kAxisHarmonicCap * r_harmonic);
    ++*rays;
    if (tracer_.intersect(Ray{x, volumeAxis(a), rmax_}, &h)) l = std::min(l, h.t);
    l = std::min(l, min_hit[a]);
    init[a] = std::clamp(l, rmin_, rmax_);
  }
  // Spherical baseline (cache/volume_zone.h): Ward's valid radius a R, R = min_i d_i or the harmonic
  // mean n / sum_i 1/d_i of the sphere samples' surface distances (Ward et al. 1988: a record serves
  // where |x - x_i| / R_i < a); R = r_max when no sample hits a surface.
  float sphere_r = rmax_;
  if (params_.zone == VolumeCacheParams::Zone::SphereMin) sphere_r = std::min(min_any, rmax_);
  if (params_.zone == VolumeCacheParams::Zone::SphereHarmonic) sphere_r = std::min(r_harmonic, rmax_);
  sphere_r = std::clamp(params_.sphere_a * sphere_r, rmin_, rmax_);
  VolumeFitParams fp;
  fp.rho = params_.zone == VolumeCacheParams::Zone::Adaptive ? params_.rho : 0.0f;
  fp.samples = params_.fit_samples;
  fp.min_length = rmin_;
  fp.medium_variation = params_.zone == VolumeCacheParams::Zone::Adaptive ? params_.medium_variation : 0.0f;
  Spectrum ss0, st0;
  coefficients(x, &ss0, &st0);
  const float sig0 = luminanceOf(st0) / std::max(luminanceOf(Spectrum(1.0f)), 1e-30f);
  (void)sig0;
  const float ynorm = 1.0f / luminanceOf(Spectrum(1.0f));
  // The re-estimate at P (docs/method.md "near field"): first scattering events of the n sphere
  // directions lie near P with density n sigma_t(P) tau(x_R, P) / (4 pi |P - x_R|^2); h is their
  // spacing, at most |P - x_R| and one mean free path 1/sigma_t(P) (the scale on which the emission
  // of the medium varies; P in clear air: no near field).
  auto reestimate = [&](const Vec3& P) {
    const float D = distance(P, x);
    float h = 0, sig = 0;
    if (D > 0) {
      Spectrum ss, st;
      coefficients(P, &ss, &st);
      sig = luminanceOf(st) * ynorm;
      const float dens = float(n) * sig * luminanceOf(tauDet(media, x, P, time)) * ynorm / (4.0f * kPi * D * D);
      if (sig > 0) h = std::min({D, 1.0f / sig, dens > 0 ? kNearFieldSpacing * std::cbrt(1.0f / dens) : D});
    }
    return set.evaluate(scene_, tracer_, media, time, P, rays, h, sig);
  };
  for (int a = 0; a < kVolumeAxes; ++a) {
    const Vec3 ax = volumeAxis(a);
    const float L0 = params_.zone == VolumeCacheParams::Zone::Adaptive ? init[a] : sphere_r;
    const VolumeAxisFit f = fitVolumeAxis(
        R.phi, L0, fp, [&](float D) { return reestimate(x + ax * D); },
        [&](float D) {
          Spectrum ss, st;
          coefficients(x + ax * D, &ss, &st);
          return luminanceOf(st) * ynorm;
        });
    R.len[a] = params_.zone == VolumeCacheParams::Zone::Adaptive ? f.length : sphere_r;
    R.G1[a] = f.G1;
    R.G2[a] = f.G2;
  }
  R.spherical = params_.zone != VolumeCacheParams::Zone::Adaptive;
  if (!R.isFinite()) return false;
  *out = R;
  return true;
}

void VolumeCache::insert(VolumeRecord r, uint64_t key) {
  r.id = uint32_t(records_.size());
  keys_.push_back(key);
  const Bounds3 b = r.bounds();
  boxes_.push_back(b);
  const float reach = r.spherical ? r.len[0] : r.maxLength();
  reach_.push_back({r.p, reach * reach});
  index_.insert(r.id, grownBox(b, r.p, kIndexGrow));
  phi_lum_sum_ += luminanceOf(r.phi);
  records_.push_back(r);
}

const std::vector<uint32_t>& VolumeCache::candidates(const Ray& ray, float t0, float t1, Scratch* s,
                                                      float grow) const {
  // Index query per piece of the segment (pieces about r_max long, so each box stays small), then
  // the exact (grown) zone box against the ray. Sorted ids: the same order as a scan.
  std::vector<uint32_t>& c = s->cand;  // reused across samples: cleared, capacity kept
  c.clear();
  if (!(t1 > t0) || records_.empty()) return c;
  const int pieces = std::clamp(int(std::ceil((t1 - t0) / std::max(rmax_, 1e-6f))), 1, 256);
  const float dt = (t1 - t0) / float(pieces);
  for (int i = 0; i < pieces; ++i) {
    Bounds3 q;
    q.expand(ray.at(t0 + dt * float(i)));
    q.expand(ray.at(t0 + dt * float(i + 1)));
    index_.appendOverlapping(q, &c, &s->stack);  // unsorted, with repeats: sorted once below
  }
  std::sort(c.begin(), c.end());
  c.erase(std::unique(c.begin(), c.end()), c.end());
  Ray r = ray;
  r.tmax = t1;
  size_t k = 0;
  for (uint32_t i : c) {
    float a, b;
    const Bounds3 bx = grow != 1.0f ? grownBox(boxes_[i], records_[i].p, std::min(grow, kIndexGrow)) : boxes_[i];
    if (bx.intersect(r, &a, &b) && b >= t0) c[k++] = i;
  }
  c.resize(k);
  return c;
}

bool VolumeCache::fluenceFrom(const std::vector<uint32_t>& cand, const Vec3& p, Spectrum* phi, bool relaxed,
                              bool* relaxed_used) const {
  float wsum = 0;
  Spectrum acc(0.0f);
  // The zone lies within the record's largest axis length of x_R (|RP'| <= max d_k, as the unit
  // direction's c sums to >= 1): a sphere test rejects most candidates before the zone test.
  for (uint32_t i : cand) {
    const Vec3 d = p - reach_[i].p;
    if (dot(d, d) >= reach_[i].r2 || !boxes_[i].contains(p)) continue;
    float w;
    Spectrum wv;
    if (volumeContribution(records_[i], p, &w, &wv)) {
      wsum += w;
      acc += wv;
    }
  }
  if (wsum > 0) {
    *phi = acc / wsum;
    return true;
  }
  if (!relaxed) return false;
  // Second try ([choice], as the surface cache's zone_scale): zones grown x2; the value is the
  // record's model at the zone boundary in P's direction (continuous with the zone, no quadratic
  // extrapolation beyond the fitted length).
  // With s = |RP|/|RP'| (zoneFraction), P is inside the grown zone iff s < 2, w = 2/s - 1.
  for (uint32_t i : cand) {
    const VolumeRecord& R = records_[i];
    const Vec3 d = p - reach_[i].p;
    if (dot(d, d) >= 4.0f * reach_[i].r2) continue;
    const VolumeZoneFraction f = zoneFraction(R, d);
    if (!(f.s < 2.0f)) continue;
    const float w = (f.s * kVolumeMaxWeight <= 2.0f ? kVolumeMaxWeight : 2.0f / f.s - 1.0f) * R.fade;
    const float mb = f.s > 0 ? f.m * std::min(1.0f, 0.999f / f.s) : 0.0f;  // at most the boundary's
    wsum += w;
    acc += volumeModelAt(R, f, mb) * w;
  }
  if (!(wsum > 0)) return false;
  *phi = acc / wsum;
  if (relaxed_used) *relaxed_used = true;
  return true;
}

bool VolumeCache::fluence(const Vec3& p, Spectrum* phi) const {
  std::vector<uint32_t> all;
  index_.forEachContaining(p, [&](uint32_t i) {
    if (boxes_[i].contains(p)) all.push_back(i);
  });
  std::sort(all.begin(), all.end());
  return fluenceFrom(all, p, phi);
}

VolumeCache::Segment VolumeCache::mediumSegment(const Ray& ray, float tmax) const {
  Segment s;
  s.t0 = kInfinity;
  s.t1 = 0;
  float a[Medium::kMaxIntervals], b[Medium::kMaxIntervals];
  for (const auto& m : scene_.media) {
    const int n = m->regionIntervals(ray, tmax, a, b);
    for (int i = 0; i < n; ++i) {
      s.t0 = std::min(s.t0, a[i]);
      s.t1 = std::max(s.t1, std::min(b[i], tmax));
    }
  }
  s.valid = s.t1 > s.t0;
  return s;
}

Spectrum VolumeCache::probe(const Vec3& p, TrackingRng& rng, uint64_t* rays) const {
  const LightSampler& L = vpt_.lights();
  if (L.empty()) return Spectrum(0.0f);
  Spectrum acc(0.0f);
  const int n = std::max(1, params_.probe_samples);
  for (int i = 0; i < n; ++i) {
    LightSample ls;
    if (!L.sample(p, Vec3(0, 0, 0), (float(i) + rng.uniform()) / float(n), Vec2{rng.uniform(), rng.uniform()}, &ls))
      continue;
    ++*rays;
    if (!tracer_.visible(p, ls.target)) continue;
    acc += ls.E * tauDet(scene_.media, p, ls.target, params_.time, kProbeStepVoxels);
  }
  return acc / float(n);
}

bool VolumeCache::propose(const Ray& ray_in, uint64_t key, Vec3* pos, bool* skipped, uint64_t* rays,
                          Scratch* scratch) const {
  *skipped = false;
  Ray ray = ray_in;
  SurfaceHit h;
  ++*rays;
  const float tmax = tracer_.intersect(ray, &h) ? h.t : kInfinity;
  Segment seg = mediumSegment(ray, tmax);
  if (!seg.valid || !std::isfinite(seg.t1)) {
    *skipped = true;
    return false;
  }
  {
    // The steps cover the part of the segment where the transmittance from the camera is above
    // kNegligibleT (fine pre-march, steps r_min/2): 64 steps over the whole 10 m segment put 3 of
    // them in the FDS corridor's visible first 0.5 m and importance was resolved on that coarse grid.
    const float h = std::max(0.5f * rmin_, 1e-4f);
    Spectrum Tp(1.0f);
    for (float t = seg.t0; t < seg.t1; t += h) {
      Spectrum ss, st;
      coefficients(ray.at(std::min(t + 0.5f * h, seg.t1)), &ss, &st);
      Tp *= exp(st * -std::min(h, seg.t1 - t));
      if (Tp.maxValue() < kNegligibleT) {
        seg.t1 = std::min(seg.t1, t + h);
        break;
      }
    }
  }
  const int K = std::max(4, params_.fill_steps);
  const float dt = (seg.t1 - seg.t0) / float(K);
  const float ynorm = 1.0f / luminanceOf(Spectrum(1.0f));
  // The scratch's buffers, reused across fill rays: w and pts are all written below before they are
  // read, c before the interval search reads it; cov starts at 0.
  std::vector<float>& w = scratch->w;
  std::vector<float>& c = scratch->c;
  std::vector<uint8_t>& cov = scratch->cov;
  std::vector<Vec3>& pts = scratch->pts;
  w.resize(K);
  c.resize(K);
  cov.assign(K, 0);
  pts.resize(K);
  Spectrum T(1.0f);
  double wsum = 0;
  for (int j = 0; j < K; ++j) {
    const float t = seg.t0 + (float(j) + 0.5f) * dt;
    pts[j] = ray.at(t);
    Spectrum ss, st;
    coefficients(pts[j], &ss, &st);
    const Spectrum Th = T * exp(st * (-0.5f * dt));
    w[j] = luminanceOf(Th * ss * dt) * ynorm;
    wsum += w[j];
    T *= exp(st * -dt);
  }
  if (!(wsum > 1e-6)) {  // empty, black (no scattering) or fully occluded medium
    *skipped = true;
    return false;
  }
  const std::vector<uint32_t>& cand = candidates(ray, seg.t0, seg.t1, scratch);
  float t0[8], t1[8];
  for (uint32_t i : cand) {
    const int n = zoneIntervals(records_[i], ray, seg.t0, seg.t1, t0, t1, 8);
    for (int q = 0; q < n; ++q) {
      const int j0 = std::max(0, int(std::ceil((t0[q] - seg.t0) / dt - 0.5f)));
      const int j1 = std::min(K - 1, int(std::floor((t1[q] - seg.t0) / dt - 0.5f)));
      for (int j = j0; j <= j1; ++j) cov[j] = 1;
    }
  }
  const double mean_rec = records_.empty() ? 0.0 : phi_lum_sum_ / double(records_.size());
  // Coverage first: a ray whose every step with medium is covered proposes nothing, and its
  // probes (the marches below) would not change that.
  bool any_unc = false;
  for (int j = 0; j < K; ++j) {
    if (w[j] <= 0) continue;
    Spectrum phi;
    if (cov[j] && !fluenceFrom(cand, pts[j], &phi)) cov[j] = 0;
    any_unc |= !cov[j];
  }
  if (!any_unc) return false;
  double total = 0, unc = 0;
  for (int j = 0; j < K; ++j) {
    if (w[j] <= 0) {
      c[j] = 0;
      continue;
    }
    // [choice] The importance of a step does not depend on whether records cover it (the probe,
    // its own stream per step): with the records' interpolated fluence for covered steps, records
    // held from other instants (spatio-temporal cache) could raise the uncovered share of a ray
    // that was below chi and add a record on a re-run of the same study.
    TrackingRng prng(hashCombine(hashCombine(params_.seed ^ 0x50524f4245ULL, key), uint64_t(j)), 9);
    const float I = std::max(float(luminanceOf(probe(pts[j], prng, rays))), float(0.1 * mean_rec));
    c[j] = w[j] * I;
    total += c[j];
    if (!cov[j]) unc += c[j];
  }
  // Nothing is known to light this segment (probe and neighbouring records give 0): only the very
  // first record is placed on such evidence, so an unlit medium gets at most a round of records.
  if (!(total > 0) && !records_.empty()) return false;
  const double share = total > 0 ? unc / total : 1.0;
  if (share < params_.chi) return false;
  // Most important uncovered interval, then its step of highest expected contribution.
  double best_sum = -1;
  int best_j = -1;
  for (int j = 0; j < K;) {
    if (cov[j] || w[j] <= 0) {
      ++j;
      continue;
    }
    double s = 0;
    int arg = j;
    int e = j;
    for (; e < K && !cov[e] && w[e] > 0; ++e) {
      s += c[e] + (total > 0 ? 0.0 : w[e]);
      if (c[e] > c[arg] || (total <= 0 && w[e] > w[arg])) arg = e;
    }
    if (s > best_sum) {
      best_sum = s;
      best_j = arg;
    }
    j = e;
  }
  if (best_j < 0) return false;
  *pos = pts[best_j];
  return true;
}

void VolumeCache::fill(const Camera& camera, tbb::task_arena& arena, VolumeCacheStats* st) {
  const auto t_start = std::chrono::steady_clock::now();
  if (scene_.media.empty()) return;
  const int W = camera.width, H = camera.height;
  const int finest = std::max(1, params_.fill_stride);
  std::vector<std::vector<uint32_t>> batches;
  std::vector<uint8_t> seen(size_t(W) * H, 0);
  for (int stride = std::max(finest, 16); stride >= finest; stride /= 2) {
    for (int q = 0; q < 4; ++q) {
      std::vector<uint32_t> b;
      for (int y = (q / 2) * stride / 2 % std::max(stride, 1); y < H; y += stride)
        for (int x = (q % 2) * stride / 2 % std::max(stride, 1); x < W; x += stride) {
          const uint32_t id = uint32_t(y) * W + x;
          if (!seen[id]) {
            seen[id] = 1;
            b.push_back(id);
          }
        }
      if (!b.empty()) batches.push_back(std::move(b));
    }
    if (stride == 1) break;
  }
  std::atomic<uint64_t> rays{0}, skipped{0}, segs{0};
  const Camera::RayBasis basis = camera.rayBasis();  // once per fill, not per camera ray
  for (const auto& batch : batches) {
    std::vector<uint8_t> active(batch.size(), 1);
    for (int round = 0; round < std::max(1, params_.max_rounds); ++round) {
      std::vector<Vec3> pos(batch.size());
      std::vector<uint8_t> want(batch.size(), 0);
      arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, batch.size()), [&](const tbb::blocked_range<size_t>& rg) {
          Scratch scratch;  // reused by the range's rays
          for (size_t i = rg.begin(); i != rg.end(); ++i) {
            if (!active[i]) continue;
            const uint32_t id = batch[i];
            const Ray ray = camera.generateRay(basis, float(id % W) + 0.5f, float(id / W) + 0.5f);
            uint64_t r = 0;
            bool sk = false;
            want[i] = propose(ray, id, &pos[i], &sk, &r, &scratch) ? 1 : 0;
            if (round == 0) {
              ++segs;
              if (sk) ++skipped;
            }
            if (!want[i]) active[i] = 0;
            rays += r;
          }
        });
      });
      std::vector<uint32_t> todo;
      for (size_t i = 0; i < batch.size(); ++i)
        if (want[i]) todo.push_back(uint32_t(i));
      if (todo.empty()) break;
      // Made in chunks (cache/fill_loop.h fillChunkSize): a chunk's candidates that a record kept
      // from an earlier chunk of this round already covers are dropped unmade, as the insert loop
      // would drop them made; the records kept are the same whatever the chunk size.
      const uint64_t round_key = uint64_t(records_.size()) << 32;
      const size_t before = records_.size();
      auto coveredThisRound = [&](const Vec3& p) {
        for (size_t q = before; q < records_.size(); ++q) {
          float w;
          Spectrum wv;
          if (volumeContribution(records_[q], p, &w, &wv)) return true;
        }
        return false;
      };
      const size_t chunk = fillChunkSize(&arena);
      std::vector<VolumeRecord> recs(std::min(chunk, todo.size()));
      std::vector<uint8_t> ok(recs.size(), 0);
      std::vector<uint32_t> make_now;
      for (size_t c0 = 0; c0 < todo.size(); c0 += chunk) {
        const size_t c1 = std::min(todo.size(), c0 + chunk);
        make_now.clear();
        for (size_t j = c0; j < c1; ++j)
          if (!coveredThisRound(pos[todo[j]])) make_now.push_back(uint32_t(j - c0));
        arena.execute([&] {
          tbb::parallel_for(size_t(0), make_now.size(), [&](size_t m) {
            const size_t k = make_now[m];
            const size_t j = c0 + k;
            uint64_t r = 0;
            const uint64_t key = hashCombine(round_key, batch[todo[j]]);
            recs[k] = VolumeRecord{};
            ok[k] = (maker_ ? maker_(pos[todo[j]], key, &recs[k], &r) : computeRecord(pos[todo[j]], key, &recs[k], &r))
                        ? 1
                        : 0;
            rays += r;
          });
        });
        bool inserted = false;  // until this chunk inserts, the check above still holds
        for (const uint32_t k : make_now) {
          if (st) ++st->computed;
          if (!ok[k]) {
            if (st) ++st->rejected_nonfinite;
            continue;
          }
          // dropped if a record kept earlier in this chunk already covers its position
          if (inserted && coveredThisRound(recs[k].p)) continue;
          insert(recs[k], hashCombine(round_key, batch[todo[c0 + k]]));
          inserted = true;
        }
      }
    }
  }
  if (st) {
    st->records = records_.size();
    st->rays += rays;
    st->segments += segs;
    st->segments_skipped += skipped;
    st->memory_bytes = memoryBytes();
    st->fill_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  }
}

Image VolumeCache::render(const Camera& camera, const RenderSettings& settings, tbb::task_arena& arena,
                          const SurfaceTermFn& surface, VolumeCacheStats* st) const {
  const auto t_start = std::chrono::steady_clock::now();
  const float step = render_step_;
  std::atomic<uint64_t> relaxed_total{0}, points_total{0};
  auto defaultSurface = [&](const SurfaceHit& h, const Vec3& n, const Vec3& wo, TrackingRng& rng, uint64_t* r) {
    Spectrum L(0.0f);
    if (h.light >= 0) L += areaRadiance(scene_.lights[h.light], h.ng, wo);
    const Spectrum& rho = scene_.materials[h.material].reflectance;
    if (rho.isBlack()) return L;
    // one irradiance sample: NEE + cosine-sampled path (reflected light only)
    LightSample ls;
    Spectrum E(0.0f);
    if (vpt_.lights().sample(h.p, n, rng.uniform(), Vec2{rng.uniform(), rng.uniform()}, &ls)) {
      const Vec3 o = offsetRayOrigin(h.p, n);
      ++*r;
      if (tracer_.visible(o, ls.target)) E += ls.E * transmittance(scene_.media, o, ls.target, params_.time, rng);
    }
    const Vec3 w = Frame::fromZ(n).fromLocal(sampleCosineHemisphere(Vec2{rng.uniform(), rng.uniform()}));
    E += vpt_.Li(Ray{offsetRayOrigin(h.p, n), w, kInfinity}, rng, false, nullptr, r) * kPi;
    return L + rho * E * kInvPi;
  };
  // The tile loop of the other renders (core/tile_renderer.h): the same samples per pixel whatever
  // the thread count, and edge samples where camera rays end on an emitter. The camera ray and the
  // march's jitter come from the pixel's low-discrepancy sequence (cameraSampleRay, as the surface
  // caches and pt), so a pixel's samples are stratified over its area (what an emitter's outline
  // needs) and over the march step; the default surface term's numbers from the sample's own stream.
  const Camera::RayBasis basis = camera.rayBasis();
  auto sample = [&](int x, int y, int s, Sampler& sampler, TileCounters& tc, Scratch& scratch, Spectrum* out) {
    uint64_t& r = tc.rays;
    uint64_t relaxed_n = 0, points_n = 0;
    TrackingRng rng(hashCombine(hashCombine(settings.seed ^ 0x52454e44ULL, Sampler::pixelStream(x, y)), uint64_t(s)), 11);
    const Ray ray = cameraSampleRay(camera, basis, sampler, x, y, s, settings.spp);
    const float jitter = sampler.get1D();
    SurfaceHit h;
    ++r;
    const bool hit = tracer_.intersect(ray, &h);
    tc.emitter = hit && h.light >= 0;
    const float tmax = hit ? h.t : kInfinity;
    Spectrum L(0.0f), T(1.0f);
    const Segment seg = mediumSegment(ray, tmax);
    if (seg.valid && std::isfinite(seg.t1)) {
      const std::vector<uint32_t>& cand = candidates(ray, seg.t0, seg.t1, &scratch, 2.0f);
      const int n = std::clamp(int(std::ceil((seg.t1 - seg.t0) / step)), 4, 1024);
      const float dt = (seg.t1 - seg.t0) / float(n);
      for (int j = 0; j < n; ++j) {
        const Vec3 p = ray.at(seg.t0 + (float(j) + jitter) * dt);
        Spectrum ss, stt;
        coefficients(p, &ss, &stt);
        if (ss.isBlack() && stt.isBlack()) continue;
        // exact for constant coefficients over the step: T (1 - e^-sigma_t dt) sigma_s/sigma_t
        Spectrum f;
        const Spectrum e = exp(stt * -dt);
        for (int b = 0; b < kSpectrumBands; ++b)
          f[b] = stt[b] > 1e-12f ? (1.0f - e[b]) * ss[b] / stt[b] : ss[b] * dt;
        if (!ss.isBlack() && T.maxValue() >= kNegligibleT) {
          Spectrum phi;
          bool relaxed = false;
          ++points_n;
          if (fluenceFrom(cand, p, &phi, true, &relaxed))
            L += T * f * phi * kInv4Pi;
          else
            ++tc.misses;
          if (relaxed) ++relaxed_n;
        }
        T *= e;
      }
    }
    if (hit) {
      const Vec3 n = dot(h.ng, ray.d) < 0 ? h.ng : h.ng * -1.0f;
      const Spectrum Ls = surface ? surface(h, n, ray.d * -1.0f, rng, &r) : defaultSurface(h, n, ray.d * -1.0f, rng, &r);
      L += T * Ls;
    }
    if (relaxed_n) relaxed_total += relaxed_n;
    if (points_n) points_total += points_n;
    *out = L;
    return true;
  };
  TileCounters total;
  Image img = renderTileLoop<Scratch>(camera, settings, arena, {}, &total, sample);  // a Scratch per tile
  if (st) {
    st->rays += total.rays;
    st->render_misses += total.misses;
    st->render_relaxed += relaxed_total;
    st->render_points += points_total;
    st->rejected_nonfinite += total.rejected;
    st->render_edge_pixels += total.edge_pixels;
    st->render_edge_samples += total.edge_samples;
    st->render_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  }
  return img;
}

}  // namespace smokevis
