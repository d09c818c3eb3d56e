// Gradients of ARIC records against exact irradiance: a record near an isotropic point light over a
// plane (E = I h / (rho^2 + h^2)^{3/2} at horizontal distance rho from the light's foot).
#include "cache/taylor_fit.h"

#include <gtest/gtest.h>

#include <cmath>

#include "cache/equivalent_sources.h"

using namespace smokevis;

namespace {
struct PointOverPlane {
  Scene scene;
  float h = 1.0f;
  Vec3 light{0, 0, 1.0f};
  PointOverPlane() {
    Light L;
    L.kind = LightKind::Point;
    L.position = light;
    L.spectrum = Spectrum(1.0f) / float(photometric(Spectrum(1.0f)));
    L.intensity_cd = 1000.0;
    scene.lights.push_back(L);
  }
  double exactLux(const Vec3& p, const Vec3& n) const {
    const Vec3 d = light - p;
    const double r = length(d);
    const double c = std::max(0.0, double(dot(n, d)) / r);
    return 1000.0 * c / (r * r);
  }
  EquivalentSources sources() const {
    EquivalentSources s(&scene, nullptr);
    EquivalentSource e;
    e.kind = EqKind::PointLight;
    e.pos = light;
    e.light = 0;
    e.I = Spectrum(1.0f);
    s.add(e);
    return s;
  }
};
}  // namespace

TEST(TaylorFit, SecondOrderBeatsFirstOrderAndIsWithinOnePercentOverTheAxis) {
  PointOverPlane s;
  const EquivalentSources eq = s.sources();
  const Vec3 n{0, 0, 1};
  for (float x0 : {0.0f, 0.4f, 1.0f}) {
    const Vec3 x{x0, 0, 0};
    for (const Vec3 a : {Vec3{1, 0, 0}, Vec3{-1, 0, 0}, normalize(Vec3{1, 1, 0})}) {
      const Spectrum E0 = eq.evaluate(x, n);
      const float L = 0.4f;  // axis length (0.4 h)
      RhoTestParams p;
      p.rho = 0;  // fit only
      const TaylorFit fit = fitAxisWithRhoTest(E0, L, p, [&](float D) { return eq.evaluate(x + a * D, n); });
      EXPECT_FLOAT_EQ(fit.length, L);
      Spectrum d1, d2, r1, r2;
      eq.derivatives(x, n, a, &d1, &d2, &r1, &r2);
      double err2 = 0, err1 = 0, err2a = 0;
      for (int j = 1; j <= 40; ++j) {
        const float D = L * j / 40.0f;
        const double exact = s.exactLux(x + a * D, n);
        err2 = std::max(err2, std::fabs(photometric(taylorValue(E0, fit.G1, fit.G2, D)) - exact) / exact);
        err1 = std::max(err1, std::fabs(photometric(E0 + d1 * D) - exact) / exact);
        err2a = std::max(err2a, std::fabs(photometric(taylorValue(E0, d1, d2, D)) - exact) / exact);
      }
      EXPECT_LT(err2, 0.01) << "x0=" << x0;
      EXPECT_LT(err2, err1) << "x0=" << x0;
      // The analytic Taylor coefficients are exact at D = 0: first derivative against the closed form.
      const double rr = x0 * x0 + 1.0;
      const double dE = 1000.0 * 3.0 * x0 / std::pow(rr, 2.5) * double(-a.x);  // d/dD of h/(rho^2+h^2)^1.5
      EXPECT_NEAR(photometric(d1), dE, 1e-3 * 1000.0);
      // Why the gradients are fitted (docs/method.md, [choice] least squares over analytic
      // derivatives): the Taylor polynomial of the point-source derivatives at D = 0 is exact only
      // near the record; over the whole axis the fit is closer (here 0.3 % against 0.3-12 %).
      EXPECT_LT(err2, err2a) << "x0=" << x0;
    }
  }
}

TEST(TaylorFit, RotationalModelMatchesTiltedNormals) {
  PointOverPlane s;
  const EquivalentSources eq = s.sources();
  const Vec3 n{0, 0, 1};
  const float alpha_max = 20.0f * kPi / 180.0f;
  for (float x0 : {0.0f, 0.5f, 1.2f}) {
    const Vec3 x{x0, 0, 0};
    const Spectrum E0 = eq.evaluate(x, n);
    for (const Vec3 a : {Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{-1, 0, 0}}) {
      RhoTestParams p;
      p.rho = 0;
      p.samples = 4;
      const TaylorFit fit = fitAxisWithRhoTest(E0, alpha_max, p, [&](float al) {
        return eq.evaluate(x, n * std::cos(al) + a * std::sin(al));
      });
      for (int j = 1; j <= 20; ++j) {
        const float al = alpha_max * j / 20.0f;
        const Vec3 nt = n * std::cos(al) + a * std::sin(al);
        const double exact = s.exactLux(x, nt);
        EXPECT_NEAR(photometric(taylorValue(E0, fit.G1, fit.G2, al)), exact, 0.005 * exact)
            << "x0=" << x0 << " alpha=" << al;
      }
    }
  }
}

TEST(TaylorFit, RhoCutsAnAxisCrossingAStepAndKeepsASmoothOne) {
  // A hard shadow edge at D = 0.3 along the axis: the value drops to 20%.
  const Spectrum E0(1.0f);
  RhoTestParams p;
  p.rho = 0.05f;
  p.min_length = 0.01f;
  const TaylorFit cut = fitAxisWithRhoTest(E0, 1.0f, p, [](float D) { return Spectrum(D < 0.3f ? 1.0f : 0.2f); });
  EXPECT_TRUE(cut.cut);
  EXPECT_LE(cut.length, 0.3f);
  EXPECT_GE(cut.length, 0.1f);
  const TaylorFit smooth =
      fitAxisWithRhoTest(E0, 1.0f, p, [](float D) { return Spectrum(1.0f + 0.5f * D - 0.2f * D * D); });
  EXPECT_FALSE(smooth.cut);
  EXPECT_FLOAT_EQ(smooth.length, 1.0f);
  EXPECT_NEAR(smooth.G1[0], 0.5f, 1e-3f);
  EXPECT_NEAR(smooth.G2[0], -0.4f, 1e-3f);
  // Step right next to the record: shrinks down to the floor.
  const TaylorFit tiny =
      fitAxisWithRhoTest(E0, 1.0f, p, [](float D) { return Spectrum(D < 0.005f ? 1.0f : 0.0f); });
  EXPECT_TRUE(tiny.cut);
  EXPECT_FLOAT_EQ(tiny.length, 0.01f);
}

TEST(TaylorFit, BlackRecordGetsFiniteGradients) {
  // A surface in dense smoke: E0 = 0 and the samples black too (weights used to overflow to inf,
  // giving NaN gradients and a rejected record), or black then lit (a light entering the axis).
  RhoTestParams p;
  p.rho = 0.1f;
  p.min_length = 0.01f;
  const TaylorFit black = fitAxisWithRhoTest(Spectrum(0.0f), 1.0f, p, [](float) { return Spectrum(0.0f); });
  EXPECT_TRUE(black.G1.isFinite() && black.G2.isFinite());
  EXPECT_EQ(black.G1[0], 0.0f);
  EXPECT_EQ(black.G2[0], 0.0f);
  EXPECT_FALSE(black.cut);
  const TaylorFit lit = fitAxisWithRhoTest(Spectrum(0.0f), 1.0f, p, [](float D) { return Spectrum(D > 0.5f ? 1.0f : 0.0f); });
  EXPECT_TRUE(lit.G1.isFinite() && lit.G2.isFinite());
  EXPECT_TRUE(lit.cut);
  EXPECT_LE(lit.length, 0.5f);
}

// A pass over a shortened axis takes the previous pass's values where its points coincide:
// gcd(f, M) of them when the new length is the previous pass's f-th point.
TEST(TaylorFit, APassReusesThePreviousPassesCoincidentPoints) {
  int evaluations = 0;
  std::vector<float> calls;
  auto value = [&](float D) {
    calls.push_back(D);
    return Spectrum(1.0f + D);
  };
  AxisPassSamples s;
  s.evaluate(6.0f, 6, value, &evaluations);  // D = 1 .. 6
  EXPECT_EQ(evaluations, 6);
  s.evaluate(3.0f, 6, value, &evaluations);  // D = 0.5 .. 3: 1, 2, 3 known (3 is the 3rd point: gcd 3)
  EXPECT_EQ(evaluations, 9);
  s.evaluate(2.0f, 6, value, &evaluations);  // D = 1/3 .. 2: 1, 2 known (2 is the 4th point: gcd 2)
  EXPECT_EQ(evaluations, 13);
  EXPECT_EQ(int(calls.size()), evaluations);
  for (int j = 0; j < 6; ++j) {
    EXPECT_NEAR(s.D[j], 2.0f * float(j + 1) / 6.0f, 1e-5f);
    EXPECT_NEAR(s.F[j][0], 1.0f + s.D[j], 1e-6f) << "each value belongs to its own point";
  }
}

// The rho test's refits evaluate no distance twice, and keep the model a fresh fit would give.
TEST(TaylorFit, RefitsEvaluateNoDistanceTwice) {
  RhoTestParams p;
  p.rho = 0.05f;
  p.samples = 6;
  auto phi = [](float D) { return Spectrum(1.0f + (D > 0.25f ? 8.0f * (D - 0.25f) * (D - 0.25f) * (D - 0.25f) : 0.0f)); };
  std::vector<float> calls;
  const TaylorFit f = fitAxisWithRhoTest(Spectrum(1.0f), 1.0f, p, [&](float D) {
    calls.push_back(D);
    return phi(D);
  });
  ASSERT_TRUE(f.cut);
  EXPECT_EQ(f.evaluations, int(calls.size()));
  for (size_t i = 0; i < calls.size(); ++i)
    for (size_t j = 0; j < i; ++j) EXPECT_GT(std::fabs(calls[i] - calls[j]), 1e-5f) << calls[i] << " twice";
  const TaylorFit fresh = fitAxisWithRhoTest(Spectrum(1.0f), f.length, p, phi);
  EXPECT_FALSE(fresh.cut) << "the kept length passes the test";
  EXPECT_NEAR(f.G1[0], fresh.G1[0], 1e-4f * (std::fabs(fresh.G1[0]) + 1e-3f));
  EXPECT_NEAR(f.G2[0], fresh.G2[0], 1e-4f * (std::fabs(fresh.G2[0]) + 1e-3f));
}
