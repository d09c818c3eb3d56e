#include "cache/aric_record.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace smokevis;

namespace {
AricRecord planeRecord(const float len[8]) {
  AricRecord R;
  R.p = {0, 0, 0};
  R.n = {0, 0, 1};
  R.u = {1, 0, 0};
  R.v = {0, 1, 0};
  for (int k = 0; k < 8; ++k) R.len[k] = len[k];
  R.E = Spectrum(1.0f);
  for (int k = 0; k < 8; ++k) R.G1[k] = R.G2[k] = R.Grot1[k] = R.Grot2[k] = Spectrum(0.0f);
  return R;
}
}  // namespace

TEST(AricZone, BoundaryPassesThroughAxisEndsAndIsStraightBetween) {
  const float len[8] = {1, 2, 3, 1, 0.5f, 1, 4, 2};
  for (int k = 0; k < 8; ++k) EXPECT_NEAR(zoneRadius(len, k * kAricBeta), len[k], 1e-5f) << k;
  // Points on the segment P1 P2 (sector 1: axes 1 and 2) are exactly on the boundary, tau linear along it.
  const float a1 = kAricBeta, a2 = 2 * kAricBeta;
  const float P1x = 2 * std::cos(a1), P1y = 2 * std::sin(a1), P2x = 3 * std::cos(a2), P2y = 3 * std::sin(a2);
  for (float t : {0.1f, 0.25f, 0.5f, 0.9f}) {
    const float x = P1x + t * (P2x - P1x), y = P1y + t * (P2y - P1y);
    const ZoneLocation z = locateInZone(len, x, y);
    EXPECT_EQ(z.k1, 1);
    EXPECT_EQ(z.k2, 2);
    EXPECT_NEAR(z.rpp, std::sqrt(x * x + y * y), 1e-5f);
    EXPECT_NEAR(z.tau, t, 1e-5f);
    // Just inside / just outside.
    EXPECT_TRUE(locateInZone(len, 0.99f * x, 0.99f * y).inside());
    EXPECT_FALSE(locateInZone(len, 1.01f * x, 1.01f * y).inside());
  }
  // Sector 7 wraps to axis 0.
  const ZoneLocation z = locateInZone(len, 1.0f, -0.1f);
  EXPECT_EQ(z.k1, 7);
  EXPECT_EQ(z.k2, 0);
}

TEST(AricZone, WeightIsZeroOnBoundaryInfiniteAtCentreAndFallsWithNormalDeviation) {
  const float len[8] = {1, 1, 2, 2, 1, 1, 0.5f, 0.5f};
  const AricRecord R = planeRecord(len);
  AricLookupParams lp;
  float w;
  Spectrum e;
  const Vec3 n{0, 0, 1};
  // Along axis 2 (+y), length 2: weight (2/r - 1).
  ASSERT_TRUE(aricContribution(R, {0, 1.0f, 0}, n, lp, &w, &e));
  EXPECT_NEAR(w, 1.0f, 1e-5f);
  ASSERT_TRUE(aricContribution(R, {0, 1.999f, 0}, n, lp, &w, &e));
  EXPECT_NEAR(w, 0.0f, 1e-3f);
  EXPECT_FALSE(aricContribution(R, {0, 2.001f, 0}, n, lp, &w, &e));
  ASSERT_TRUE(aricContribution(R, {0, 0, 0}, n, lp, &w, &e));
  EXPECT_GE(w, kAricMaxWeight * 0.99f);
  // Tilted normal: factor (1 - alpha/alpha_max).
  const float alpha = 0.5f * lp.alpha_max;
  ASSERT_TRUE(aricContribution(R, {0, 1.0f, 0}, {std::sin(alpha), 0, std::cos(alpha)}, lp, &w, &e));
  EXPECT_NEAR(w, 0.5f, 1e-4f);
  EXPECT_FALSE(aricContribution(R, {0, 1.0f, 0}, {std::sin(1.01f * lp.alpha_max), 0, std::cos(1.01f * lp.alpha_max)},
                                lp, &w, &e));
  // Off the tangent plane (a parallel surface above) and behind (in front of R): rejected.
  EXPECT_FALSE(aricContribution(R, {0, 0.5f, 0.5f}, n, lp, &w, &e));
  EXPECT_FALSE(aricContribution(R, {0.3f, 0, -0.05f}, n, lp, &w, &e));  // behind R
}

TEST(AricZone, TranslationalInterpolationBetweenAxesUsesTau) {
  const float len[8] = {1, 1, 1, 1, 1, 1, 1, 1};
  AricRecord R = planeRecord(len);
  R.G1[0] = Spectrum(1.0f);   // E grows along axis 0
  R.G1[1] = Spectrum(-1.0f);  // and falls along axis 1
  R.G2[1] = Spectrum(2.0f);
  // On axis 0: E + D; on axis 1: E - D + D^2; between, (1-tau)(D) + tau(-D + D^2).
  const float D = 0.5f;
  EXPECT_NEAR(aricExtrapolate(R, {D, 0, 0}, {0, 0, 1})[3], 1.0f + D, 1e-5f);
  const Vec3 on1 = Vec3{std::cos(kAricBeta), std::sin(kAricBeta), 0} * D;
  EXPECT_NEAR(aricExtrapolate(R, on1, {0, 0, 1})[3], 1.0f - D + D * D, 1e-5f);
  const float th = 0.3f;
  ZoneLocation z;
  const Spectrum mid = aricExtrapolate(R, {D * std::cos(th), D * std::sin(th), 0}, {0, 0, 1}, &z);
  // Between the axes each model is taken at the fraction r = |RP| / |RP'| of its length (here 1).
  const float r = D / z.rpp;
  EXPECT_GT(r, D);  // |RP'| < 1 between equal axes of length 1: the chord
  EXPECT_NEAR(mid[3], 1.0f + (1 - z.tau) * r + z.tau * (-r + r * r), 1e-5f);
  // Equal axis lengths: tau = sin(phi) / (sin(beta - phi) + sin(phi)).
  EXPECT_NEAR(z.tau, std::sin(th) / (std::sin(kAricBeta - th) + std::sin(th)), 1e-5f);
}

// The blend of the two axis models is exact for a linear field E + g.RP, whatever the axis lengths
// (the slide's common D = |RP| is not: 7.6 % of the gradient term short on a bisector).
TEST(AricZone, TranslationalBlendIsExactForALinearField) {
  const float len[8] = {1.0f, 0.3f, 0.7f, 1.2f, 0.5f, 0.9f, 0.4f, 0.8f};
  AricRecord R = planeRecord(len);
  const Vec3 g{0.5f, -0.3f, 0};  // E + g.RP > 0 over the zone (the value is clamped >= 0)
  for (int k = 0; k < kAricAxes; ++k) R.G1[k] = Spectrum(dot(g, R.axis(k)));
  for (int i = 0; i < 64; ++i) {
    const float th = 2.0f * kPi * (float(i) + 0.37f) / 64.0f;
    const Vec3 dir{std::cos(th), std::sin(th), 0};
    const float reach = zoneRadius(len, th);
    for (const float f : {0.2f, 0.6f, 0.99f}) {
      const Vec3 p = dir * (f * reach);
      EXPECT_NEAR(aricExtrapolate(R, p, {0, 0, 1})[3], 1.0f + dot(g, p), 1e-5f) << "theta " << th << " at " << f;
    }
  }
}

TEST(AricZone, RotationalInterpolationGivesNearerAxisTheWeight) {
  const float len[8] = {1, 1, 1, 1, 1, 1, 1, 1};
  AricRecord R = planeRecord(len);
  R.Grot1[0] = Spectrum(1.0f);  // tilting towards axis 0 raises E
  R.Grot1[1] = Spectrum(0.0f);
  const float alpha = 0.1f;
  // Tilt almost exactly towards axis 0 (psi -> 0): the axis-0 coefficient must dominate.
  const float psi = 0.01f;
  const Vec3 n{std::sin(alpha) * std::cos(psi), std::sin(alpha) * std::sin(psi), std::cos(alpha)};
  const float e = aricExtrapolate(R, {0, 0, 0}, n)[0];
  EXPECT_NEAR(e, 1.0f + (1 - psi / kAricBeta) * alpha, 1e-4f);
  EXPECT_GT(e - 1.0f, 0.95f * alpha);  // the slide's literal (psi/beta) order would give ~0
}

// The spatio-temporal fade w_f multiplies the record's weight (METHOD.md 4.3), not its value.
TEST(AricZone, FadeScalesTheWeightOnly) {
  AricRecord R;
  R.n = {0, 0, 1};
  R.u = {1, 0, 0};
  R.v = {0, 1, 0};
  for (float& l : R.len) l = 1.0f;
  R.E = Spectrum(2.0f);
  AricLookupParams lp;
  float w1 = 0, w2 = 0;
  Spectrum v1, v2;
  ASSERT_TRUE(aricContribution(R, {0.3f, 0.1f, 0}, {0, 0, 1}, lp, &w1, &v1));
  R.fade = 0.25f;
  ASSERT_TRUE(aricContribution(R, {0.3f, 0.1f, 0}, {0, 0, 1}, lp, &w2, &v2));
  EXPECT_NEAR(w2, 0.25f * w1, 1e-6f * w1);
  EXPECT_NEAR(v2[10] / w2, v1[10] / w1, 1e-5f);
  R.fade = 0.0f;
  EXPECT_FALSE(aricContribution(R, {0.3f, 0.1f, 0}, {0, 0, 1}, lp, &w2, &v2)) << "a faded-out record contributes";
}

TEST(AricRecordBounds, ContainTheZone) {
  const float len[8] = {1, 2, 3, 1, 0.5f, 1, 4, 2};
  AricRecord R = planeRecord(len);
  R.n = normalize(Vec3{0.3f, 0.4f, 0.8f});
  const Frame f = Frame::fromZ(R.n);
  R.u = f.x;
  R.v = f.y;
  const Bounds3 b = R.bounds();
  for (int i = 0; i < 64; ++i) {
    const float th = 2 * kPi * i / 64;
    const float r = zoneRadius(len, th) * 0.999f;
    EXPECT_TRUE(b.contains(R.p + (R.u * std::cos(th) + R.v * std::sin(th)) * r)) << i;
  }
  EXPECT_TRUE(R.isFinite());
  R.G1[3][5] = NAN;
  EXPECT_FALSE(R.isFinite());
}

namespace {
// The zone tests and weight of aricContribution written plainly (every test exact, in the order of
// METHOD.md 2.3/2.5), against which the cheap rejects of aricInZone are checked.
// 0: outside the zone, 1: in the zone with weight <= 0, 2: contributes (weight, value).
int plainContribution(const AricRecord& R, const Vec3& p, const Vec3& n, const AricLookupParams& lp, float* weight,
                      Spectrum* value) {
  const float alpha = std::atan2(length(cross(n, R.n)), dot(n, R.n));
  if (!(alpha < lp.alpha_max)) return 0;
  const Vec3 d = p - R.p;
  ZoneLocation z = locateInZone(R.len, dot(d, R.u), dot(d, R.v));
  z.rpp *= lp.zone_scale;
  if (!z.inside()) return 0;
  if (std::fabs(dot(d, R.n)) > lp.max_plane_offset * z.rpp) return 0;
  if (dot(d, n + R.n) * 0.5f < -lp.front_eps * std::max(z.rp, 1e-6f)) return 0;
  const float wr = z.rp > z.rpp / kAricMaxWeight ? z.rpp / z.rp - 1.0f : kAricMaxWeight;
  const float w = wr * (1.0f - alpha / lp.alpha_max);
  if (!(w > 0)) return 1;
  *weight = w;
  *value = aricExtrapolate(R, p, n) * w;
  return 2;
}
}  // namespace

TEST(AricZone, CheapRejectsGiveTheExactTestsDecisionsBitForBit) {
  // Points and normals crowded at every boundary the cheap rejects anticipate (zone edge, plane
  // slab, front test, alpha_max), on records with random frames, lengths and gradients.
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> U(0, 1);
  int agree = 0, accepted = 0;
  for (int r = 0; r < 200; ++r) {
    float len[8];
    for (float& l : len) l = 0.05f + 2.0f * U(rng) * U(rng);
    AricRecord R = planeRecord(len);
    R.p = {10 * U(rng) - 5, 10 * U(rng) - 5, 10 * U(rng) - 5};
    R.n = normalize(Vec3{U(rng) - 0.5f, U(rng) - 0.5f, U(rng) - 0.5f});
    if (r % 4 == 0) R.n = {0, 0, 1};  // axis-aligned walls: parallel normals, alpha exactly 0
    const Frame f = Frame::fromZ(R.n);
    R.u = f.x;
    R.v = f.y;
    for (int k = 0; k < 8; ++k) {
      R.G1[k] = Spectrum(U(rng) - 0.5f);
      R.G2[k] = Spectrum(U(rng) - 0.5f);
      R.Grot1[k] = Spectrum(U(rng) - 0.5f);
      R.Grot2[k] = Spectrum(U(rng) - 0.5f);
    }
    AricLookupParams lp;
    if (r % 3 == 1) lp.zone_scale = 1.5f;
    const Bounds3 zb = R.zoneBounds(), rb = R.bounds(1.5f);
    for (int q = 0; q < 200; ++q) {
      const float th = 2 * kPi * U(rng);
      const float edge = [&] {  // relative distance to the boundary being probed
        const float e = std::pow(10.0f, -7.0f + 5.0f * U(rng));
        return U(rng) < 0.5f ? 1 - e : 1 + e;
      }();
      const float rpp = zoneRadius(len, th) * lp.zone_scale;
      const float rp = (q % 4 == 0 ? U(rng) : edge) * rpp;
      float h = (U(rng) - 0.5f) * 0.1f * rp;
      if (q % 4 == 1) h = (U(rng) < 0.5f ? -1 : 1) * lp.max_plane_offset * rpp * edge;
      const Vec3 p = R.p + (R.u * std::cos(th) + R.v * std::sin(th)) * rp + R.n * h;
      // Normal at an angle near alpha_max (or 0, or up to 120 deg) from n_R, random azimuth.
      float al = q % 3 == 0 ? lp.alpha_max * edge : (q % 3 == 1 ? 0.0f : 2.1f * U(rng));
      const float ps = 2 * kPi * U(rng);
      const Vec3 n = normalize(R.n * std::cos(al) + (R.u * std::cos(ps) + R.v * std::sin(ps)) * std::sin(al));
      float w0 = -1, w1 = -1;
      Spectrum v0(-1.0f), v1(-1.0f);
      const int plain = plainContribution(R, p, n, lp, &w0, &v0);
      const bool a = plain == 2;
      const bool b = aricContribution(R, p, n, lp, &w1, &v1);
      ASSERT_EQ(a, b) << "record " << r << " query " << q;
      if (a) {
        ASSERT_EQ(w0, w1);
        for (int k = 0; k < kSpectrumBands; ++k) ASSERT_EQ(v0[k], v1[k]);
        ++accepted;
        // The index boxes hold every point a record accepts.
        EXPECT_TRUE(rb.contains(p));
        if (lp.zone_scale == 1.0f) {
          EXPECT_TRUE(zb.contains(p));
        }
      }
      AricHit hit;
      ASSERT_EQ(aricInZone(R, AricQuery(p, n, lp), &hit), plain >= 1);
      ++agree;
    }
  }
  EXPECT_GT(accepted, agree / 10);
}
