#include "cache/aric_record.h"

#include <cmath>

namespace smokevis {

namespace {
constexpr float kTwoPi = 2.0f * kPi;

inline float wrapAngle(float a) {
  a = std::fmod(a, kTwoPi);
  return a < 0 ? a + kTwoPi : a;
}

// Sector of azimuth theta: k1 = floor(theta / beta), phi = theta - k1 beta.
inline void sectorOf(float theta, int* k1, float* phi) {
  theta = wrapAngle(theta);
  int k = int(theta / kAricBeta);
  if (k >= kAricAxes) k = kAricAxes - 1;
  *k1 = k;
  *phi = std::min(std::max(theta - float(k) * kAricBeta, 0.0f), kAricBeta);
}

// Polar equation of the line P1 P2 (see header).
inline void boundary(float d1, float d2, float phi, float* rpp, float* tau) {
  const float s1 = std::sin(phi), s2 = std::sin(kAricBeta - phi);
  const float den = d2 * s2 + d1 * s1;
  *rpp = d1 * d2 * std::sin(kAricBeta) / den;
  *tau = d1 * s1 / den;
}
}  // namespace

ZoneLocation locateInZone(const float len[kAricAxes], float x, float y) {
  ZoneLocation z;
  z.rp = std::sqrt(x * x + y * y);
  sectorOf(std::atan2(y, x), &z.k1, &z.phi);
  z.k2 = (z.k1 + 1) % kAricAxes;
  boundary(len[z.k1], len[z.k2], z.phi, &z.rpp, &z.tau);
  return z;
}

float zoneRadius(const float len[kAricAxes], float theta) {
  int k1;
  float phi, rpp, tau;
  sectorOf(theta, &k1, &phi);
  boundary(len[k1], len[(k1 + 1) % kAricAxes], phi, &rpp, &tau);
  return rpp;
}

Bounds3 AricRecord::bounds(float scale) const {
  const float r = maxLength() * scale;
  // The disc of radius r around p in the plane with normal n has half-extent r*sqrt(1 - n_i^2)
  // along world axis i; add the out-of-plane slab (AricLookupParams::max_plane_offset <= 0.1).
  Bounds3 b;
  Vec3 h;
  for (int i = 0; i < 3; ++i) h[i] = r * std::sqrt(std::max(0.0f, 1.0f - n[i] * n[i])) + 0.1f * r * std::fabs(n[i]);
  b.lo = p - h;
  b.hi = p + h;
  return b;
}

bool AricRecord::isFinite() const {
  if (!smokevis::isFinite(p) || !smokevis::isFinite(n) || !E.isFinite()) return false;
  for (int k = 0; k < kAricAxes; ++k) {
    if (!(len[k] > 0) || !std::isfinite(len[k])) return false;
    if (!G1[k].isFinite() || !G2[k].isFinite() || !Grot1[k].isFinite() || !Grot2[k].isFinite()) return false;
  }
  return true;
}

namespace {
// E_Tr + E_Rot for a located point; alpha and the tilt sector given.
inline Spectrum extrapolate(const AricRecord& R, const ZoneLocation& z, float alpha, const Vec3& n) {
  const float D = z.rp;
  Spectrum e = R.E;
  // Translational: (1 - tau) (G1_k1 D + G2_k1 D^2/2) + tau (G1_k2 D + G2_k2 D^2/2), E counted once.
  // Each axis model is evaluated at most at its own (validated) length: between a short and a long
  // axis, |RP| exceeds the short one's length, where its quadratic was never checked ([choice],
  // docs/method.md: hold the end value).
  const float a1 = (1.0f - z.tau), a2 = z.tau;
  const float Da = std::min(D, R.len[z.k1]), Db = std::min(D, R.len[z.k2]);
  const float D1a = Da, D2a = 0.5f * Da * Da, D1b = Db, D2b = 0.5f * Db * Db;
  const Spectrum& g11 = R.G1[z.k1];
  const Spectrum& g21 = R.G2[z.k1];
  const Spectrum& g12 = R.G1[z.k2];
  const Spectrum& g22 = R.G2[z.k2];
  for (int b = 0; b < kSpectrumBands; ++b)
    e.v[b] += a1 * (g11.v[b] * D1a + g21.v[b] * D2a) + a2 * (g12.v[b] * D1b + g22.v[b] * D2b);
  if (alpha > 0) {
    // Tilt direction: n projected on the tangent plane, azimuth psi.
    const float tx = dot(n, R.u), ty = dot(n, R.v);
    if (tx * tx + ty * ty > 0) {
      int j1;
      float psi;
      sectorOf(std::atan2(ty, tx), &j1, &psi);
      const int j2 = (j1 + 1) % kAricAxes;
      const float t = psi / kAricBeta;  // 0 at axis j1: weight (1 - t) on j1 (slide's order fixed)
      const float A1 = alpha, A2 = 0.5f * alpha * alpha;
      const Spectrum& r11 = R.Grot1[j1];
      const Spectrum& r21 = R.Grot2[j1];
      const Spectrum& r12 = R.Grot1[j2];
      const Spectrum& r22 = R.Grot2[j2];
      for (int b = 0; b < kSpectrumBands; ++b)
        e.v[b] += (1.0f - t) * (r11.v[b] * A1 + r21.v[b] * A2) + t * (r12.v[b] * A1 + r22.v[b] * A2);
    }
  }
  for (float& x : e.v) x = x > 0 ? x : 0.0f;
  return e;
}

inline float normalAngle(const Vec3& a, const Vec3& b) {
  // atan2 form is accurate for small angles (acos is not).
  return std::atan2(length(cross(a, b)), dot(a, b));
}
}  // namespace

Spectrum aricExtrapolate(const AricRecord& R, const Vec3& p, const Vec3& n, ZoneLocation* loc) {
  const Vec3 d = p - R.p;
  const ZoneLocation z = locateInZone(R.len, dot(d, R.u), dot(d, R.v));
  if (loc) *loc = z;
  return extrapolate(R, z, normalAngle(n, R.n), n);
}

bool aricContribution(const AricRecord& R, const Vec3& p, const Vec3& n, const AricLookupParams& lp,
                      float* weight, Spectrum* weighted_value) {
  const float alpha = normalAngle(n, R.n);
  if (!(alpha < lp.alpha_max)) return false;
  const Vec3 d = p - R.p;
  const float h = dot(d, R.n);
  ZoneLocation z = locateInZone(R.len, dot(d, R.u), dot(d, R.v));
  z.rpp *= lp.zone_scale;
  if (!z.inside()) return false;
  if (std::fabs(h) > lp.max_plane_offset * z.rpp) return false;
  if (dot(d, n + R.n) * 0.5f < -lp.front_eps * std::max(z.rp, 1e-6f)) return false;
  const float wr = z.rp > z.rpp / kAricMaxWeight ? z.rpp / z.rp - 1.0f : kAricMaxWeight;
  const float w = wr * (1.0f - alpha / lp.alpha_max);
  if (!(w > 0)) return false;
  *weight = w;
  *weighted_value = extrapolate(R, z, alpha, n) * w;
  return true;
}

}  // namespace smokevis
