#include "core/light_sampler.h"

#include <gtest/gtest.h>

#include <random>

#include "tests/common/test_scenes.h"

using namespace smokevis;
using namespace smokevis::testing;

TEST(AliasTable, FrequenciesFollowWeights) {
  const std::vector<double> w = {1, 0, 3, 0.5, 10, 2.5};
  AliasTable t(w);
  double total = 0;
  for (double x : w) total += x;
  std::vector<int> count(w.size());
  const int N = 200000;
  for (int i = 0; i < N; ++i) {
    float pmf;
    const uint32_t k = t.sample((float(i) + 0.5f) / float(N), &pmf);
    ++count[k];
    EXPECT_FLOAT_EQ(pmf, float(w[k] / total));
  }
  for (size_t k = 0; k < w.size(); ++k) {
    EXPECT_NEAR(double(count[k]) / N, w[k] / total, 1e-3) << k;
    EXPECT_FLOAT_EQ(t.pmf(uint32_t(k)), float(w[k] / total));
  }
}

TEST(AliasTable, ThousandLightsConstantTime) {
  std::vector<double> w(1000);
  for (size_t i = 0; i < w.size(); ++i) w[i] = 1.0 + double(i % 7);
  AliasTable t(w);
  EXPECT_EQ(t.size(), 1000u);
  double s = 0;
  for (size_t i = 0; i < w.size(); ++i) s += t.pmf(uint32_t(i));
  EXPECT_NEAR(s, 1.0, 1e-5);
}

TEST(LightSampler, SelectionIsPowerProportional) {
  Scene s;
  const uint32_t black = addMaterial(s, 0.0f);
  addPointLight(s, {0, 0, 1}, 100.0);  // 400 pi lm
  addPointLight(s, {0, 0, 2}, 300.0);  // 1200 pi lm
  // 1 m^2 emitter of 400 cd/m^2: pi * 400 lm.
  addAreaLightQuad(s, {0, 0, 3}, {0, 1, 3}, {1, 1, 3}, {1, 0, 3}, 400.0, black);
  LightSampler ls(s);
  const double total = 400 + 1200 + 400;  // in units of pi lm
  EXPECT_NEAR(ls.lightPmf(0), 400 / total, 1e-5);
  EXPECT_NEAR(ls.lightPmf(1), 1200 / total, 1e-5);
  EXPECT_NEAR(ls.lightPmf(2), 400 / total, 1e-5);
  EXPECT_NEAR(ls.pdfArea(0), 400 / total, 1e-5);  // pmf / area, 1 m^2
  EXPECT_EQ(ls.primitiveCount(), 4u);
}

TEST(LightSampler, AreaSampleIsUnbiasedForIrradiance) {
  // E at the centre below a 1x1 emitter at height 1: pi L F, F from the corner formula x4.
  Scene s;
  const uint32_t black = addMaterial(s, 0.0f);
  const double L = 1000;
  addAreaLightQuad(s, {-0.5f, -0.5f, 1}, {-0.5f, 0.5f, 1}, {0.5f, 0.5f, 1}, {0.5f, -0.5f, 1}, L, black);
  LightSampler ls(s);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> U(0.0f, 1.0f);
  double sum = 0;
  const int N = 200000;
  for (int i = 0; i < N; ++i) {
    LightSample x;
    if (ls.sample({0, 0, 0}, {0, 0, 1}, U(rng), {U(rng), U(rng)}, &x)) {
      sum += photometric(x.E);
      EXPECT_FALSE(x.delta);
      EXPECT_GT(x.pdf, 0);
    }
  }
  const double X = 0.5, sx = std::sqrt(1 + X * X);
  const double F = 4 * (2 * X / sx * std::atan(X / sx)) / (2 * M_PI);
  EXPECT_NEAR(sum / N, M_PI * L * F, 0.005 * M_PI * L * F);
}

TEST(Lights, SpotConeFalloffAndFlux) {
  Light l;
  l.kind = LightKind::Spot;
  l.intensity_cd = 100;
  l.frame = Frame::fromZ({0, 0, 1});  // photometric axis -z (pointing down)
  l.cos_inner = std::cos(20 * kPi / 180);
  l.cos_outer = std::cos(30 * kPi / 180);
  EXPECT_DOUBLE_EQ(candelaToward(l, {0, 0, -1}), 100.0);
  EXPECT_DOUBLE_EQ(candelaToward(l, normalize(Vec3{1, 0, -0.1f})), 0.0);
  const double mid = candelaToward(l, {std::sin(25 * kPi / 180), 0, -std::cos(25 * kPi / 180)});
  EXPECT_GT(mid, 10.0);
  EXPECT_LT(mid, 90.0);
  // Flux by quadrature over the cone.
  double q = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double c = -1 + 2 * (i + 0.5) / n;
    q += candelaToward(l, {float(std::sqrt(1 - c * c)), 0, float(-c)}) * 2 * M_PI * (2.0 / n);
  }
  EXPECT_NEAR(luminousFluxOfPointLight(l), q, 1e-3 * q);
}
