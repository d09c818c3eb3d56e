#include "cache/aric_record.h"

#include <cmath>

namespace smokevis {

namespace {
constexpr float kTwoPi = 2.0f * kPi;

inline float wrapAngle(float a) {
  // fmod(a, 2 pi) == a exactly for |a| < 2 pi (atan2's range): skip the call there.
  if (!(std::fabs(a) < kTwoPi)) a = std::fmod(a, kTwoPi);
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

// Sector of the point (x, y) != 0 by comparisons (no atan2): k = floor(theta / beta) for theta =
// atan2(y, x) in [0, 2 pi), beta = pi/4 -- the octant from the signs, then which side of the
// diagonal. (A point on an axis goes to the sector that starts there, except theta = pi with y = +0,
// which goes to sector 3 at phi = beta instead of sector 4 at phi = 0: the same boundary point.)
inline int sectorOfPoint(float x, float y) {
  if (y >= 0) return x > 0 ? (y < x ? 0 : 1) : (y > -x ? 2 : 3);
  return x < 0 ? (y > x ? 4 : 5) : (y < -x ? 6 : 7);
}

// cos(k beta), sin(k beta) for k = 0..8 (axis k's direction in the (u, v) frame).
constexpr float kAxisCos[kAricAxes + 1] = {1, 0.70710678f, 0, -0.70710678f, -1, -0.70710678f, 0, 0.70710678f, 1};
constexpr float kAxisSin[kAricAxes + 1] = {0, 0.70710678f, 1, 0.70710678f, 0, -0.70710678f, -1, -0.70710678f, 0};

// locateInZone with |RP| = sqrt(x^2 + y^2) already known. boundary() with the sines taken from the
// point itself: |RP| sin(phi) = a_k1 x P and |RP| sin(beta - phi) = P x a_k2 (2D cross products,
// clamped >= 0 against rounding), so |RP'| = |RP| d1 d2 sin(beta) / (d2 |RP| sin(beta - phi) +
// d1 |RP| sin(phi)) and tau = d1 |RP| sin(phi) / (same): no atan2, sin per lookup.
inline ZoneLocation locate(const float len[kAricAxes], float x, float y, float rp) {
  ZoneLocation z;
  z.rp = rp;
  if (!(rp > 0)) {  // x_R itself: sector 0 at phi = 0, as atan2(0, 0) = 0 gives
    z.k1 = 0;
    z.k2 = 1;
    z.rpp = z.zone_rpp = len[0];
    z.tau = 0;
    return z;
  }
  const int k = sectorOfPoint(x, y);
  z.k1 = k;
  z.k2 = (k + 1) % kAricAxes;
  const float S1 = std::max(kAxisCos[k] * y - kAxisSin[k] * x, 0.0f);
  const float S2 = std::max(kAxisSin[k + 1] * x - kAxisCos[k + 1] * y, 0.0f);
  const float d1 = len[z.k1], d2 = len[z.k2];
  const float den = d2 * S2 + d1 * S1;
  z.rpp = z.zone_rpp = rp * d1 * d2 * 0.70710678f / den;  // sin(beta) = sqrt(2) / 2
  z.tau = d1 * S1 / den;
  return z;
}
}  // namespace

ZoneLocation locateInZone(const float len[kAricAxes], float x, float y) {
  return locate(len, x, y, std::sqrt(x * x + y * y));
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

Bounds3 AricRecord::zoneBounds() const {
  const float r = maxLength();
  Bounds3 b;
  b.expand(p);
  for (int k = 0; k < kAricAxes; ++k) b.expand(p + axis(k) * len[k]);
  const float m = std::max(std::max(std::fabs(p.x), std::fabs(p.y)), std::fabs(p.z));
  Vec3 h;
  for (int i = 0; i < 3; ++i) h[i] = 0.1f * r * std::fabs(n[i]) + 1e-3f * r + 1e-6f * (m + r);
  b.lo = b.lo - h;
  b.hi = b.hi + h;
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
// E_Tr + E_Rot for a located point, alpha and the tilt sector given: out(b, value of band b),
// each band clamped >= 0. One pass over the bands, in the order of the formula (E, then the
// translational term, then the rotational one), so every caller gets the same numbers.
template <class Out>
inline void extrapolateBands(const AricRecord& R, const ZoneLocation& z, float alpha, const Vec3& n, Out&& out) {
  // Translational: (1 - tau) (G1_k1 Da + G2_k1 Da^2/2) + tau (G1_k2 Db + G2_k2 Db^2/2), E counted
  // once, with each axis model taken at the same fraction r = |RP| / |RP'| of its own length
  // (Da = r d_k1, Db = r d_k2; [choice] docs/method.md "Between two axes"): P = r P', and
  // P' = (1 - tau) P1 + tau P2, so RP = (1 - tau) Da a_k1 + tau Db a_k2 and the blend is exact
  // for a linear field (the slide's common D = |RP| is 1 - cos(beta/2) = 7.6 % short of the gradient
  // on the bisector of equal axes). On an axis it is |RP|; on the boundary the two validated end
  // values; beyond the zone (relaxed lookups, r > 1) the end values are held.
  const float r = z.zone_rpp > 0 ? std::min(z.rp / z.zone_rpp, 1.0f) : 0.0f;
  const float a1 = (1.0f - z.tau), a2 = z.tau;
  const float Da = r * R.len[z.k1], Db = r * R.len[z.k2];
  const float D1a = Da, D2a = 0.5f * Da * Da, D1b = Db, D2b = 0.5f * Db * Db;
  const float* e0 = R.E.v.data();
  const float* g11 = R.G1[z.k1].v.data();
  const float* g21 = R.G2[z.k1].v.data();
  const float* g12 = R.G1[z.k2].v.data();
  const float* g22 = R.G2[z.k2].v.data();
  if (alpha > 0) {
    // Tilt direction: n projected on the tangent plane, azimuth psi.
    const float tx = dot(n, R.u), ty = dot(n, R.v);
    if (tx * tx + ty * ty > 0) {
      int j1;
      float psi;
      sectorOf(std::atan2(ty, tx), &j1, &psi);
      const int j2 = (j1 + 1) % kAricAxes;
      const float t = psi / kAricBeta;  // 0 at axis j1: weight (1 - t) on j1 (slide's order fixed)
      const float t1 = 1.0f - t;
      const float A1 = alpha, A2 = 0.5f * alpha * alpha;
      const float* r11 = R.Grot1[j1].v.data();
      const float* r21 = R.Grot2[j1].v.data();
      const float* r12 = R.Grot1[j2].v.data();
      const float* r22 = R.Grot2[j2].v.data();
      for (int b = 0; b < kSpectrumBands; ++b) {
        float e = e0[b] + (a1 * (g11[b] * D1a + g21[b] * D2a) + a2 * (g12[b] * D1b + g22[b] * D2b));
        e = e + (t1 * (r11[b] * A1 + r21[b] * A2) + t * (r12[b] * A1 + r22[b] * A2));
        out(b, e > 0 ? e : 0.0f);
      }
      return;
    }
  }
  for (int b = 0; b < kSpectrumBands; ++b) {
    const float e = e0[b] + (a1 * (g11[b] * D1a + g21[b] * D2a) + a2 * (g12[b] * D1b + g22[b] * D2b));
    out(b, e > 0 ? e : 0.0f);
  }
}

inline Spectrum extrapolate(const AricRecord& R, const ZoneLocation& z, float alpha, const Vec3& n) {
  Spectrum e;
  extrapolateBands(R, z, alpha, n, [&](int b, float x) { e.v[b] = x; });
  return e;
}

inline float normalAngle(const Vec3& a, const Vec3& b) {
  // atan2 form is accurate for small angles (acos is not).
  return std::atan2(length(cross(a, b)), dot(a, b));
}

// tan^2(alpha_max (1 + 1e-3) + 1e-6): the cheap normal reject's threshold. The margin (>= 1e-6 rad
// and >= 0.1% of alpha_max) is far above the few-ulp rounding of the exact test's atan2, so the
// cheap test never rejects what the exact one accepts.
float tan2Reject(float alpha_max) {
  const double a = double(alpha_max) * 1.001 + 1e-6;
  if (!(a < 1.5707963267948966)) return kInfinity;
  const double t = std::tan(a);
  return float(t * t);
}
}  // namespace

AricQuery::AricQuery(const Vec3& p_, const Vec3& n_, const AricLookupParams& lp_) : p(p_), n(n_), lp(lp_) {
  // Lookups of one cache share alpha_max: remember the last threshold (per thread).
  thread_local float last_alpha = -1.0f, last_tan2 = 0.0f;
  if (lp.alpha_max != last_alpha) {
    last_tan2 = tan2Reject(lp.alpha_max);
    last_alpha = lp.alpha_max;
  }
  tan2_reject = last_tan2;
}

Spectrum aricExtrapolate(const AricRecord& R, const Vec3& p, const Vec3& n, ZoneLocation* loc) {
  const Vec3 d = p - R.p;
  const ZoneLocation z = locateInZone(R.len, dot(d, R.u), dot(d, R.v));
  if (loc) *loc = z;
  return extrapolate(R, z, normalAngle(n, R.n), n);
}

bool aricInZone(const AricRecord& R, const AricQuery& q, AricHit* hit) {
  const AricLookupParams& lp = q.lp;
  // Cheap rejects first (no trigonometry). Normal cone: c <= 0 means alpha >= 90 deg > alpha_max.
  const Vec3 nx = cross(q.n, R.n);
  const float c = dot(q.n, R.n), s2 = dot(nx, nx);
  if (c < 0 || s2 > c * c * q.tan2_reject) return false;
  const Vec3 d = q.p - R.p;
  const float x = dot(d, R.u), y = dot(d, R.v), h = dot(d, R.n);
  const float rp2 = x * x + y * y;
  // |RP'| <= max(d_k1, d_k2) (the boundary is a segment between the two axis ends): outside the
  // disc of radius max d_k (widened by 1e-4 against rounding) is outside the zone and its slab.
  float lmax = R.len[0];
  for (int k = 1; k < kAricAxes; ++k) lmax = R.len[k] > lmax ? R.len[k] : lmax;
  const float bound = lmax * lp.zone_scale * 1.0001f;
  if (!(rp2 < bound * bound) || std::fabs(h) > lp.max_plane_offset * bound) return false;
  const float rp = std::sqrt(rp2);
  // Ward's in-front test (exact: only |RP| needed).
  if (dot(d, q.n + R.n) * 0.5f < -lp.front_eps * std::max(rp, 1e-6f)) return false;
  // The exact tests.
  ZoneLocation z = locate(R.len, x, y, rp);
  z.rpp *= lp.zone_scale;
  if (!z.inside()) return false;
  if (std::fabs(h) > lp.max_plane_offset * z.rpp) return false;
  // = normalAngle(n, n_R); atan2(+0, c > 0) is +0 exactly (parallel normals: a flat wall).
  const float alpha = s2 == 0 && c > 0 ? 0.0f : std::atan2(std::sqrt(s2), c);
  if (!(alpha < lp.alpha_max)) return false;
  hit->z = z;
  hit->alpha = alpha;
  return true;
}

bool aricWeight(const AricRecord& R, const AricQuery& q, AricHit* hit) {
  if (!aricInZone(R, q, hit)) return false;
  const ZoneLocation& z = hit->z;
  const float wr = z.rp > z.rpp / kAricMaxWeight ? z.rpp / z.rp - 1.0f : kAricMaxWeight;
  const float w = wr * (1.0f - hit->alpha / q.lp.alpha_max) * R.fade;
  if (!(w > 0)) return false;
  hit->w = w;
  return true;
}

void aricAccumulate(const AricRecord& R, const AricQuery& q, const AricHit& hit, Spectrum* acc) {
  const float w = hit.w;
  float* a = acc->v.data();
  extrapolateBands(R, hit.z, hit.alpha, q.n, [&](int b, float x) { a[b] += x * w; });
}

bool aricContribution(const AricRecord& R, const AricQuery& q, float* weight, Spectrum* weighted_value) {
  AricHit hit;
  if (!aricWeight(R, q, &hit)) return false;
  *weight = hit.w;
  const float w = hit.w;
  extrapolateBands(R, hit.z, hit.alpha, q.n, [&](int b, float x) { weighted_value->v[b] = x * w; });
  return true;
}

bool aricContribution(const AricRecord& R, const Vec3& p, const Vec3& n, const AricLookupParams& lp,
                      float* weight, Spectrum* weighted_value) {
  return aricContribution(R, AricQuery(p, n, lp), weight, weighted_value);
}

}  // namespace smokevis
