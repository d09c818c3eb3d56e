#include "cache/equivalent_sources.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/media.h"

namespace smokevis {

// The scalar part of term(): term = s.I x g, times the light's intensity towards p for a
// PointLight (*w_out gets the direction to the source). g <= 0: no contribution.
static inline float geometry(const EquivalentSource& s, const Vec3& p, const Vec3& n, Vec3* w_out) {
  if (s.kind == EqKind::Directional) return dot(n, s.pos);
  const Vec3 d = s.pos - p;
  const float r2 = lengthSquared(d);
  if (!(r2 > 0)) return 0.0f;
  const float inv_r = 1.0f / std::sqrt(r2);
  const Vec3 w = d * inv_r;
  const float c = dot(n, w);
  if (c <= 0) return 0.0f;
  *w_out = w;
  switch (s.kind) {
    case EqKind::Isotropic:
    case EqKind::PointLight:
      return c / r2;
    case EqKind::Reflector:
    case EqKind::Emitter: {
      const float ce = -dot(s.normal, w);
      return ce > 0 ? ce * c / r2 : 0.0f;
    }
    default:
      return 0.0f;
  }
}

// *e += term (s.I x g, the light's intensity towards -w for a PointLight), times *ratio if given:
// the one place the 41-band product is formed, for term() and both re-estimate loops.
static inline void addTerm(const Scene& scene, const EquivalentSource& s, float g, const Vec3& w,
                           const Spectrum* ratio, Spectrum* e) {
  if (s.kind == EqKind::PointLight) {
    Spectrum t = intensityToward(scene.lights[s.light], -w) * s.I * g;
    if (ratio) t *= *ratio;
    *e += t;
  } else if (ratio) {
    for (int b = 0; b < kSpectrumBands; ++b) e->v[b] += (s.I.v[b] * g) * ratio->v[b];
  } else {
    for (int b = 0; b < kSpectrumBands; ++b) e->v[b] += s.I.v[b] * g;
  }
}

Spectrum EquivalentSources::term(const EquivalentSource& s, const Vec3& p, const Vec3& n) const {
  Spectrum e(0.0f);
  Vec3 w;
  const float g = geometry(s, p, n, &w);
  if (g > 0) addTerm(*scene_, s, g, w, nullptr, &e);
  return e;
}

Spectrum EquivalentSources::evaluate(const Vec3& p, const Vec3& n, bool origin_visible_only) const {
  Spectrum e(0.0f);
  for (const auto& s : src_) {
    if (!s.visible_at_origin && origin_visible_only) continue;
    Vec3 w;
    const float g = geometry(s, p, n, &w);
    if (g > 0) addTerm(*scene_, s, g, w, nullptr, &e);
  }
  return e;
}

bool EquivalentSources::visibleFrom(const EquivalentSource& s, const Vec3& p, const Vec3& n) const {
  if (!tracer_) return true;
  const Vec3 o = offsetRayOrigin(p, n);
  if (s.kind == EqKind::Directional) {
    Ray r{o, s.pos, kInfinity};
    return !tracer_->occluded(r);
  }
  const Vec3 to = (s.kind == EqKind::PointLight) ? s.pos : offsetRayOrigin(s.pos, s.normal);
  return tracer_->visible(o, to);
}

// [choice] The per-light transmittance's march: steps of 2 voxels, not half a voxel. The ratio
// tau(p, y_l) / tau(x_R, y_l) is a smooth correction along paths that share most of their voxels;
// on the smoke corridor (192 x 108, t = 120 s, 4 seeds) the error was the same (away from the
// emitters 0.0821 -> 0.0817) at ~8 % less surface fill.
constexpr float kSmokeStepVoxels = 2.0f;

Vec3 directionalFarPoint(const Scene& scene, const Vec3& o, const Vec3& dir) {
  return o + dir * (2.0f * length(scene.bounds().diagonal()) + distance(o, scene.bounds().center()) + 1.0f);
}

void EquivalentSources::setSmoke(const std::vector<std::shared_ptr<Medium>>* media, float time, const Vec3& origin) {
  smoke_.clear();
  media_ = media && !media->empty() && scene_ ? media : nullptr;
  if (!media_) return;
  time_ = time;
  std::vector<int> slot_of_light(scene_->lights.size(), -1);
  slot_of_source_.assign(src_.size(), -1);
  std::vector<double> wsum;
  std::vector<Vec3> acc;
  for (size_t i = 0; i < src_.size(); ++i) {
    const auto& s = src_[i];
    if (!s.direct() || size_t(s.light) >= slot_of_light.size()) continue;
    int& slot = slot_of_light[size_t(s.light)];
    if (slot < 0) {
      slot = int(smoke_.size());
      smoke_.push_back({});
      wsum.push_back(0);
      acc.push_back(Vec3(0, 0, 0));
    }
    slot_of_source_[i] = slot;
    if (s.kind == EqKind::Directional) {
      smoke_[size_t(slot)].y = directionalFarPoint(*scene_, origin, s.pos);
      wsum[size_t(slot)] = -1;  // fixed
      continue;
    }
    if (wsum[size_t(slot)] < 0) continue;
    const double w = std::max(photometric(s.I), 1e-30);
    acc[size_t(slot)] += s.pos * float(w);
    wsum[size_t(slot)] += w;
  }
  for (size_t k = 0; k < smoke_.size(); ++k) {
    if (wsum[k] > 0) smoke_[k].y = acc[k] / float(wsum[k]);
    smoke_[k].tau_ref = exp(opticalDepth(*media_, origin, smoke_[k].y, time_, kSmokeStepVoxels) * -1.0f);
  }
  ratio_.resize(smoke_.size());
  ratio_ready_.assign(smoke_.size(), 0);
}

const Spectrum& EquivalentSources::smokeRatio(int slot, const Vec3& o) const {
  const size_t k = size_t(slot);
  if (!ratio_ready_[k]) {
    const LightSmoke& L = smoke_[k];
    const Spectrum tau = exp(opticalDepth(*media_, o, L.y, time_, kSmokeStepVoxels) * -1.0f);
    for (int b = 0; b < kSpectrumBands; ++b) ratio_[k][b] = L.tau_ref[b] > 1e-30f ? tau[b] / L.tau_ref[b] : 0.0f;
    ratio_ready_[k] = 1;
  }
  return ratio_[k];
}

Spectrum EquivalentSources::evaluateVisible(const Vec3& p, const Vec3& n, const std::vector<uint8_t>* vis_mask,
                                            uint64_t* rays) const {
  Spectrum e(0.0f);
  const bool smoke = !smoke_.empty();
  if (smoke) std::fill(ratio_ready_.begin(), ratio_ready_.end(), uint8_t(0));
  const Vec3 o = offsetRayOrigin(p, n);
  // The scalar geometry first, the 41-band product only for what counts (the sources' loop is
  // most of a surface record's fits): the same numbers as term() (I x g, then the smoke ratio).
  for (size_t i = 0; i < src_.size(); ++i) {
    const auto& s = src_[i];
    Vec3 w;
    const float g = geometry(s, p, n, &w);
    if (!(g > 0)) continue;
    const bool test = s.direct() || !vis_mask || (*vis_mask)[i];
    if (test) {
      if (s.I.isBlack()) continue;
      if (rays) ++*rays;
      if (!visibleFrom(s, p, n)) continue;
    }
    const int slot = smoke && i < slot_of_source_.size() ? slot_of_source_[i] : -1;
    addTerm(*scene_, s, g, w, slot >= 0 ? &smokeRatio(slot, o) : nullptr, &e);
  }
  return e;
}

void EquivalentSources::derivatives(const Vec3& x, const Vec3& n, const Vec3& a, Spectrum* d1, Spectrum* d2,
                                    Spectrum* r1, Spectrum* r2) const {
  Spectrum t1(0.0f), t2(0.0f), q1(0.0f), q2(0.0f);
  // Step for the finite differences of non-isotropic kinds: small next to the closest source.
  float rmin = kInfinity;
  for (const auto& s : src_)
    if (s.kind != EqKind::Directional) rmin = std::min(rmin, distance(s.pos, x));
  const float h = std::isfinite(rmin) ? 1e-2f * rmin : 1e-3f;
  const float ha = 1e-2f;
  for (const auto& s : src_) {
    if (!s.visible_at_origin) continue;
    if (s.kind == EqKind::Isotropic) {
      const Vec3 d = s.pos - x;
      const float r2 = lengthSquared(d);
      if (!(r2 > 0)) continue;
      const float r = std::sqrt(r2);
      const float nd = dot(n, d), ad = dot(a, d);
      if (nd <= 0) continue;
      const float r5 = r2 * r2 * r;
      t1 += s.I * (3.0f * nd * ad / r5);
      t2 += s.I * (3.0f * nd * (5.0f * ad * ad / r2 - 1.0f) / r5);
      q1 += s.I * (ad / (r2 * r));
      q2 -= s.I * (nd / (r2 * r));
    } else {
      const Spectrum f0 = term(s, x, n);
      const Spectrum fp = term(s, x + a * h, n), fm = term(s, x - a * h, n);
      t1 += (fp - fm) * (0.5f / h);
      t2 += (fp + fm - f0 * 2.0f) * (1.0f / (h * h));
      const Vec3 np = n * std::cos(ha) + a * std::sin(ha), nm = n * std::cos(ha) - a * std::sin(ha);
      const Spectrum gp = term(s, x, np), gm = term(s, x, nm);
      q1 += (gp - gm) * (0.5f / ha);
      q2 += (gp + gm - f0 * 2.0f) * (1.0f / (ha * ha));
    }
  }
  *d1 = t1;
  *d2 = t2;
  *r1 = q1;
  *r2 = q2;
}

std::vector<uint8_t> EquivalentSources::importantIndirect(const Vec3& x, const Vec3& n, int k) const {
  std::vector<uint8_t> mask(src_.size(), 0);
  std::vector<std::pair<float, uint32_t>> c;
  c.reserve(src_.size());
  for (size_t i = 0; i < src_.size(); ++i)
    if (!src_[i].direct()) c.push_back({float(photometric(term(src_[i], x, n))), uint32_t(i)});
  const size_t m = std::min(c.size(), size_t(std::max(k, 0)));
  // Ties broken by index: deterministic.
  std::partial_sort(c.begin(), c.begin() + m, c.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  });
  for (size_t i = 0; i < m; ++i) mask[c[i].second] = 1;
  return mask;
}

}  // namespace smokevis
