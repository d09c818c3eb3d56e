#include "cache/record_sampling.h"

#include <cmath>

#include "core/media.h"

namespace smokevis {

void hemisphereResolution(int samples, int* M, int* N) {
  *M = std::max(2, int(std::lround(std::sqrt(double(std::max(samples, 12)) / 3.0))));
  *N = 3 * *M;
}

bool hemisphereSource(const HemisphereSample& h, float cells, EquivalentSource* e) {
  if (h.L.isBlack()) return false;
  *e = EquivalentSource{};
  if (std::isfinite(h.dist)) {
    e->pos = h.hit_p;
    e->normal = h.hit_n;
    // I = L d^2 / (N pdf), pdf = cos / pi; Reflector: divided by the patch cosine towards x_R.
    e->I = h.L * (kPi * h.dist * h.dist / (cells * std::max(h.cos_theta, 1e-6f)));
    const float ci = dot(h.hit_n, -h.wi);
    if (ci >= kReflectorMinCos) {
      e->kind = EqKind::Reflector;
      e->I = e->I / ci;
    } else {
      e->kind = EqKind::Isotropic;
    }
  } else {
    e->kind = EqKind::Directional;
    e->pos = h.wi;
    e->I = h.L * (kPi / (cells * std::max(h.cos_theta, 1e-6f)));
  }
  return e->I.isFinite();
}

float harmonicMeanDistance(const HemisphereGather& g, bool hits_only) {
  double inv_sum = 0;
  size_t hits = 0;
  for (const HemisphereSample& h : g.s)
    if (std::isfinite(h.dist)) {
      inv_sum += 1.0 / std::max(h.dist, 1e-6f);
      ++hits;
    }
  return inv_sum > 0 ? float(double(hits_only ? hits : g.s.size()) / inv_sum) : kInfinity;
}

void gatherHemisphere(const PathTracer& pt, const Vec3& p, const Frame& f, int samples, uint64_t seed,
                      uint64_t stream, HemisphereGather* out) {
  hemisphereResolution(samples, &out->M, &out->N);
  const int M = out->M, N = out->N;
  out->s.assign(size_t(M) * N, HemisphereSample{});
  out->E = Spectrum(0.0f);
  out->rays = out->nonfinite = 0;
  Sampler sampler(seed);
  const Vec3 o = offsetRayOrigin(p, f.z);
  double sum = 0, sum2 = 0;
  std::array<double, kSpectrumBands> acc{};
  for (int j = 0; j < M; ++j)
    for (int k = 0; k < N; ++k) {
      const uint32_t idx = uint32_t(j * N + k);
      sampler.startStream(stream, idx, 0);
      const Vec2 u = sampler.get2D();
      const float s2 = (float(j) + u.x) / float(M);
      const float sin_t = std::sqrt(s2), cos_t = std::sqrt(std::max(0.0f, 1.0f - s2));
      const float phi = 2.0f * kPi * (float(k) + u.y) / float(N);
      HemisphereSample& h = out->s[idx];
      h.j = j;
      h.k = k;
      h.cos_theta = cos_t;
      h.wi = f.fromLocal({sin_t * std::cos(phi), sin_t * std::sin(phi), cos_t});
      SurfaceHit hit;
      bool any = false;
      PathStart start;
      start.prev_pdf = 0;
      start.first_emission = false;
      Spectrum L = pt.Li(Ray{o, h.wi, kInfinity}, sampler, &out->rays, start, &hit, &any);
      if (!L.isFinite()) {
        ++out->nonfinite;
        L = Spectrum(0.0f);
      }
      h.L = L;
      if (any) {
        h.dist = distance(hit.p, p);
        h.hit_p = hit.p;
        h.hit_n = faceForward(hit.ng, -h.wi);
      }
      for (int b = 0; b < kSpectrumBands; ++b) acc[b] += L[b];
      const double y = kPi * photometric(L);
      sum += y;
      sum2 += y * y;
    }
  const double cells = double(M) * N;
  for (int b = 0; b < kSpectrumBands; ++b) out->E[b] = float(kPi * acc[b] / cells);
  const double mean = sum / cells;
  out->var_lux = std::max(0.0, (sum2 / cells - mean * mean) / std::max(1.0, cells - 1));
}

namespace {
// Unit normal of the emissive triangle of `light` closest to point y (area lights are usually
// flat, so the first triangle is normally it).
Vec3 emitterNormal(const Scene& scene, const Light& light, const Vec3& y) {
  const TriangleMesh& m = scene.mesh;
  float best = kInfinity;
  Vec3 nb{0, 0, 1};
  const uint32_t count = std::min<uint32_t>(light.tri_count, 256);
  for (uint32_t t = light.tri_begin; t < light.tri_begin + count; ++t) {
    const Vec3 ng = m.geometricNormal(t);
    const float len = length(ng);
    if (!(len > 0)) continue;
    const Vec3 nn = ng / len;
    const Vec3& p0 = m.positions[m.triangles[t].v[0]];
    const Vec3 c = (p0 + m.positions[m.triangles[t].v[1]] + m.positions[m.triangles[t].v[2]]) / 3.0f;
    const float d = std::fabs(dot(y - p0, nn)) + 1e-3f * distance(y, c);
    if (d < best) {
      best = d;
      nb = nn;
    }
  }
  return nb;
}
}  // namespace

// Smoke between the record and a light ([choice], docs/method.md "Surface records in smoke"): the
// source's intensity carries the transmittance tau(x_R, x_i) from the record (deterministic optical
// depth); the fits' re-estimates rescale it per light (EquivalentSources::setSmoke).
static void attenuate(const PathTracer& pt, const Scene& scene, const Vec3& o, const EquivalentSource& s,
                      Spectrum* I) {
  if (!pt.hasMedia()) return;
  const Vec3 end = s.kind == EqKind::Directional ? directionalFarPoint(scene, o, s.pos) : s.pos;
  *I *= exp(opticalDepth(scene.media, o, end, pt.time()) * -1.0f);
}

Spectrum gatherDirect(const PathTracer& pt, const Scene& scene, const Vec3& p, const Vec3& n, int samples,
                      uint64_t seed, uint64_t stream, EquivalentSources* eq, double* var_lux, uint64_t* rays) {
  Spectrum E(0.0f);
  *var_lux = 0;
  const RayTracer& tracer = pt.tracer();
  const Vec3 o = offsetRayOrigin(p, n);
  int n_delta = 0;
  bool has_area = false;
  for (const Light& l : scene.lights) {
    if (l.kind == LightKind::Area)
      has_area = true;
    else
      ++n_delta;
  }
  const bool exact_delta = n_delta <= kMaxExactDeltaLights;
  if (exact_delta) {
    for (size_t li = 0; li < scene.lights.size(); ++li) {
      const Light& l = scene.lights[li];
      if (l.kind == LightKind::Area) continue;
      EquivalentSource s;
      s.light = int32_t(li);
      bool vis;
      if (l.kind == LightKind::Directional) {
        s.kind = EqKind::Directional;
        s.pos = normalize(-l.direction);
        s.I = l.spectrum;
        ++*rays;
        vis = dot(n, s.pos) > 0 && !tracer.occluded(Ray{o, s.pos, kInfinity});
      } else {
        s.kind = EqKind::PointLight;
        s.pos = l.position;
        s.I = Spectrum(1.0f);
        ++*rays;
        vis = dot(n, l.position - p) > 0 && tracer.visible(o, l.position);
      }
      s.visible_at_origin = vis;
      attenuate(pt, scene, o, s, &s.I);
      if (vis) E += eq->term(s, p, n);
      eq->add(s);
    }
  }
  if (!has_area && exact_delta) return E;
  const LightSampler& ls = pt.lightSampler();
  if (ls.empty() || samples <= 0) return E;
  Sampler sampler(seed);
  double sum = 0, sum2 = 0;
  const float inv = 1.0f / float(samples);
  for (int i = 0; i < samples; ++i) {
    sampler.startStream(stream, uint32_t(i), 0);
    const float us = sampler.get1D();
    const Vec2 u = sampler.get2D();
    LightSample x;
    double y = 0;
    if (ls.sample(p, n, us, u, &x) && !(x.delta && exact_delta) && x.E.isFinite()) {
      const Light& l = scene.lights[x.light];
      EquivalentSource s;
      s.light = x.light;
      ++*rays;
      if (x.infinite) {
        s.kind = EqKind::Directional;
        s.pos = x.wi;
        s.I = x.E * (inv / std::max(dot(n, x.wi), 1e-6f));
        s.visible_at_origin = !tracer.occluded(Ray{o, x.wi, kInfinity});
      } else if (x.delta) {
        // Sampled point/spot light: intensity scale 1 / (samples * pmf).
        s.kind = EqKind::PointLight;
        s.pos = l.position;
        const Spectrum I = intensityToward(l, -x.wi);
        const float d2 = x.distance * x.distance, c = std::max(dot(n, x.wi), 1e-6f);
        // x.E = I c / (d^2 pmf)  ->  1/pmf = x.E d^2 / (I c), photometrically.
        const double iy = photometric(I);
        s.I = Spectrum(iy > 0 ? float(photometric(x.E) * d2 / (iy * c)) * inv : 0.0f);
        s.visible_at_origin = tracer.visible(o, x.target);
      } else {
        // Area light sample: Lambertian emitter point, I(w') = L_e (n_e . -w') / (samples p_A).
        s.kind = EqKind::Emitter;
        s.pos = x.target;
        Vec3 ne = emitterNormal(scene, l, x.target);
        if (dot(ne, p - x.target) < 0) ne = -ne;
        s.normal = ne;
        const float c = std::max(dot(n, x.wi), 1e-6f), ce = std::max(dot(ne, -x.wi), 1e-6f);
        s.I = x.E * (x.distance * x.distance / (c * ce) * inv);
        s.visible_at_origin = tracer.visible(o, x.target);
      }
      attenuate(pt, scene, o, s, &s.I);
      if (s.I.isFinite()) {
        if (s.visible_at_origin) {
          const Spectrum t = eq->term(s, p, n);
          E += t;
          y = photometric(t) * samples;
        }
        eq->add(s);
      }
    }
    sum += y;
    sum2 += y * y;
  }
  const double mean = sum / samples;
  *var_lux = std::max(0.0, (sum2 / samples - mean * mean) / std::max(1, samples - 1));
  return E;
}

}  // namespace smokevis
