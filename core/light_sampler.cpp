#include "core/light_sampler.h"

#include "core/geometry.h"

namespace smokevis {

AliasTable::AliasTable(const std::vector<double>& weights) {
  const size_t n = weights.size();
  if (n == 0) return;
  double total = 0;
  for (double w : weights) total += (w > 0 && std::isfinite(w)) ? w : 0.0;
  if (!(total > 0)) return;
  prob_.assign(n, 1.0f);
  alias_.resize(n);
  pmf_.resize(n);
  std::vector<double> scaled(n);
  std::vector<uint32_t> small, large;
  for (size_t i = 0; i < n; ++i) {
    const double w = (weights[i] > 0 && std::isfinite(weights[i])) ? weights[i] : 0.0;
    pmf_[i] = float(w / total);
    scaled[i] = w / total * double(n);
    alias_[i] = uint32_t(i);
    (scaled[i] < 1.0 ? small : large).push_back(uint32_t(i));
  }
  while (!small.empty() && !large.empty()) {
    const uint32_t s = small.back(), l = large.back();
    small.pop_back();
    prob_[s] = float(scaled[s]);
    alias_[s] = l;
    scaled[l] = (scaled[l] + scaled[s]) - 1.0;
    if (scaled[l] < 1.0) {
      large.pop_back();
      small.push_back(l);
    }
  }
  // Leftovers (round-off) keep prob 1 and alias themselves.
  for (uint32_t i : large) prob_[i] = 1.0f;
  for (uint32_t i : small) prob_[i] = 1.0f;
}

uint32_t AliasTable::sample(float u, float* pmf) const {
  const size_t n = prob_.size();
  const float x = u * float(n);
  uint32_t i = uint32_t(x);
  if (i >= n) i = uint32_t(n - 1);
  const float frac = x - float(i);
  const uint32_t r = frac < prob_[i] ? i : alias_[i];
  if (pmf) *pmf = pmf_[r];
  return r;
}

LightSampler::LightSampler(const Scene& scene) : scene_(scene) {
  const TriangleMesh& m = scene.mesh;
  const Bounds3 b = scene.bounds();
  if (!b.empty()) {
    scene_center_ = b.center();
    scene_radius_ = 0.5f * length(b.diagonal());
  }
  const float scene_radius = scene_radius_;
  std::vector<double> w;
  for (size_t l = 0; l < scene.lights.size(); ++l) {
    const Light& lt = scene.lights[l];
    if (lt.kind == LightKind::Area) continue;
    prims_.push_back({int32_t(l), 0, Vec3{}});
    w.push_back(luminousFlux(lt, m, scene_radius));
  }
  // Area lights: every triangle tagged with the light (mesh.light is the source of truth).
  for (uint32_t t = 0; t < m.triangles.size(); ++t) {
    const int32_t l = m.light[t];
    if (l < 0 || size_t(l) >= scene.lights.size() || scene.lights[l].kind != LightKind::Area) continue;
    const Light& lt = scene.lights[l];
    double s = photometric(lt.spectrum);
    if (!(s > 0)) s = kLuminousEfficacy * radiometric(lt.spectrum);
    const double a = m.area(t);
    if (!(a > 0) || !(s > 0)) continue;
    prims_.push_back({l, t, normalize(m.geometricNormal(t))});
    w.push_back(s * kPi * a * (lt.two_sided ? 2.0 : 1.0));
  }
  table_ = AliasTable(w);
  tri_pdf_area_.assign(m.triangles.size(), 0.0f);
  if (table_.empty()) return;
  for (size_t i = 0; i < prims_.size(); ++i) {
    const Primitive& pr = prims_[i];
    if (scene.lights[pr.light].kind == LightKind::Area) tri_pdf_area_[pr.tri] = table_.pmf(uint32_t(i)) / m.area(pr.tri);
  }
}

double LightSampler::lightPmf(int32_t l) const {
  double s = 0;
  for (size_t i = 0; i < prims_.size(); ++i)
    if (prims_[i].light == l) s += table_.pmf(uint32_t(i));
  return s;
}

bool LightSampler::sample(const Vec3& p, const Vec3& n, float u_select, Vec2 u, LightSample* ls) const {
  ScaledLightSample s;
  if (!sampleScaled(p, n, u_select, u, &s)) return false;
  ls->E = *s.spectrum * s.scale;
  ls->wi = s.wi;
  ls->distance = s.distance;
  ls->target = s.target;
  ls->pdf = s.pdf;
  ls->light = s.light;
  ls->delta = s.delta;
  ls->infinite = s.infinite;
  return true;
}

bool LightSampler::sampleScaled(const Vec3& p, const Vec3& n, float u_select, Vec2 u, ScaledLightSample* ls) const {
  if (table_.empty()) return false;
  float pmf = 0;
  const Primitive& pr = prims_[table_.sample(u_select, &pmf)];
  if (!(pmf > 0)) return false;
  const Light& lt = scene_.lights[pr.light];
  const bool surface = lengthSquared(n) > 0;
  ls->light = pr.light;
  switch (lt.kind) {
    case LightKind::Point:
    case LightKind::Spot: {
      const Vec3 d = lt.position - p;
      const float d2 = lengthSquared(d);
      if (!(d2 > 0)) return false;
      const float dist = std::sqrt(d2);
      const Vec3 wi = d / dist;
      const float cosp = surface ? dot(n, wi) : 1.0f;
      if (!(cosp > 0)) return false;
      const double cd = candelaToward(lt, -wi);
      if (!(cd > 0)) return false;
      ls->spectrum = &lt.spectrum;
      ls->scale = float(cd * cosp / (double(d2) * pmf));
      ls->wi = wi;
      ls->distance = dist;
      ls->target = lt.position;
      ls->pdf = 0;
      ls->delta = true;
      ls->infinite = false;
      return true;
    }
    case LightKind::Directional: {
      const Vec3 wi = -normalize(lt.direction);
      const float cosp = surface ? dot(n, wi) : 1.0f;
      if (!(cosp > 0)) return false;
      ls->spectrum = &lt.spectrum;
      ls->scale = cosp / pmf;
      ls->wi = wi;
      ls->distance = kInfinity;
      ls->target = p + wi * (2.0f * scene_radius_ + length(p - scene_center_) + 1.0f);
      ls->pdf = 0;
      ls->delta = true;
      ls->infinite = true;
      return true;
    }
    case LightKind::Area: {
      const TriangleMesh& m = scene_.mesh;
      const Triangle& t = m.triangles[pr.tri];
      const Vec3 q = sampleTriangleUniform(m.positions[t.v[0]], m.positions[t.v[1]], m.positions[t.v[2]], u);
      const Vec3& ng = pr.ng;  // normalize(m.geometricNormal(pr.tri))
      const Vec3 d = q - p;
      const float d2 = lengthSquared(d);
      if (!(d2 > 0)) return false;
      const float dist = std::sqrt(d2);
      const Vec3 wi = d * (1.0f / dist);  // one division, not three
      const float cosl = -dot(ng, wi);  // > 0 when the receiver is in front of the emitter
      if (!(cosl > 0) && !(lt.two_sided && cosl < 0)) return false;
      const float cosp = surface ? dot(n, wi) : 1.0f;
      if (!(cosp > 0)) return false;
      const float pdf_area = tri_pdf_area_[pr.tri];
      const float pdf = pdf_area * d2 / std::fabs(cosl);
      if (!(pdf > 0) || !std::isfinite(pdf)) return false;
      ls->spectrum = &lt.spectrum;
      ls->scale = cosp / pdf;
      ls->wi = wi;
      ls->distance = dist;
      ls->target = offsetRayOrigin(q, cosl > 0 ? ng : -ng);
      ls->pdf = pdf;
      ls->delta = false;
      ls->infinite = false;
      return true;
    }
  }
  return false;
}

}  // namespace smokevis
