// The hemisphere samples' equivalent sources (cache/record_sampling.h hemisphereSource): re-estimated
// away from the record, they must follow the true irradiance of the surfaces they sampled, grazing
// hits included (docs/method.md "Equivalent sources"), and the harmonic mean distance.
#include "cache/record_sampling.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cache/equivalent_sources.h"

namespace smokevis {
namespace {

// Irradiance at (w, 0, 0), normal +y, from the wall x = 0, 0 <= y <= H, |z| <= Z, of uniform
// radiance 1 towards +x: E = int int cos_P cos_wall / d^2 dA = int_0^H int_-Z^Z w y / d^4 dz dy,
// d^2 = w^2 + y^2 + z^2. The z integral in closed form (int dz / (a^2 + z^2)^2 =
// z / (2 a^2 (a^2 + z^2)) + atan(z / a) / (2 a^3)), y by the midpoint rule on 20000 steps.
double wallIrradiance(double w, double H, double Z) {
  const int n = 20000;
  double e = 0;
  for (int i = 0; i < n; ++i) {
    const double y = (i + 0.5) * H / n, a2 = w * w + y * y, a = std::sqrt(a2);
    const double iz = 2.0 * (Z / (2.0 * a2 * (a2 + Z * Z)) + std::atan(Z / a) / (2.0 * a2 * a));
    e += w * y * iz * (H / n);
  }
  return e;
}

// A record on the floor (normal +y) at distance w0 from the wall, its cosine-weighted hemisphere
// samples traced analytically (M x N jittered cells as gatherHemisphere lays them out); rays that
// miss the wall escape with no radiance.
HemisphereGather wallGather(float w0, float H, float Z, int M) {
  HemisphereGather g;
  g.M = M;
  g.N = 3 * M;
  std::mt19937 rng(12345);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const Frame f = Frame::fromZ({0, 1, 0});
  for (int j = 0; j < g.M; ++j)
    for (int k = 0; k < g.N; ++k) {
      HemisphereSample h;
      const float s2 = (float(j) + u(rng)) / float(g.M), sin_t = std::sqrt(s2), cos_t = std::sqrt(1.0f - s2);
      const float phi = 2.0f * kPi * (float(k) + u(rng)) / float(g.N);
      h.cos_theta = cos_t;
      h.wi = f.fromLocal({sin_t * std::cos(phi), sin_t * std::sin(phi), cos_t});
      h.L = Spectrum(0.0f);
      if (h.wi.x < 0) {
        const float t = -w0 / h.wi.x;
        const Vec3 p = Vec3{w0, 0, 0} + h.wi * t;
        if (p.y <= H && std::fabs(p.z) <= Z) {
          h.dist = t;
          h.hit_p = {0.0f, p.y, p.z};
          h.hit_n = {1, 0, 0};
          h.L = Spectrum(1.0f);
        }
      }
      g.s.push_back(h);
    }
  return g;
}

TEST(RecordSampling, ReflectorSourcesFollowAPerpendicularWallsIrradianceGrazingHitsIncluded) {
  // Floor record 0.1 m from a 2.5 m x 10 m wall (a record near a corner); P moved 0.05 m towards
  // and away from it. Seen from the record most of the wall is grazing (cos_i = w / d < 0.1 beyond
  // 1 m); a grazing patch's contribution changes as cos_i(omega') / cos_i(omega_i) when P moves, which
  // an isotropic stand-in misses (the old rule, isotropic below cos_i = 0.1: +4.5 % towards the
  // wall, -4.5 % away from it).
  const float w0 = 0.1f, H = 2.5f, Z = 5.0f;
  const HemisphereGather g = wallGather(w0, H, Z, 48);
  EquivalentSources eq;
  for (const HemisphereSample& h : g.s) {
    EquivalentSource e;
    if (hemisphereSource(h, float(g.s.size()), &e)) eq.add(e);
  }
  const Vec3 n{0, 1, 0};
  // At the record the sources give the estimator's own value, pi / cells sum L.
  double est = 0;
  for (const HemisphereSample& h : g.s) est += kPi * photometric(h.L) / double(g.s.size());
  const double y1 = photometric(Spectrum(1.0f));
  EXPECT_NEAR(photometric(eq.evaluate({w0, 0, 0}, n, false)), est, 1e-4 * est);
  EXPECT_NEAR(est / y1, wallIrradiance(w0, H, Z), 0.01 * wallIrradiance(w0, H, Z));
  for (float D : {-0.5f * w0, 0.5f * w0}) {
    const double exact = wallIrradiance(w0 + D, H, Z);
    const double re = photometric(eq.evaluate({w0 + D, 0, 0}, n, false)) / y1;
    std::printf("P at %.2f m from the wall: re-estimate %.4f exact %.4f (%+.2f %%)\n", w0 + D, re, exact,
                100.0 * (re / exact - 1.0));
    EXPECT_NEAR(re, exact, 0.01 * exact) << "P at " << w0 + D << " m from the wall";
  }
}

TEST(RecordSampling, HarmonicMeanDistanceOverAllSamplesOrOverHits) {
  HemisphereGather g;
  g.s.resize(4);
  g.s[0].dist = 1.0f;
  g.s[1].dist = 2.0f;  // the other two escaped (infinite distance)
  // Ward: n / sum 1/d over all n samples, escaped ones 1/d = 0: 4 / 1.5; hits only: 2 / 1.5.
  EXPECT_FLOAT_EQ(harmonicMeanDistance(g), 4.0f / 1.5f);
  EXPECT_FLOAT_EQ(harmonicMeanDistance(g, true), 2.0f / 1.5f);
  g.s.resize(2);
  g.s[0].dist = g.s[1].dist = kInfinity;
  EXPECT_EQ(harmonicMeanDistance(g), kInfinity);
}

}  // namespace
}  // namespace smokevis
