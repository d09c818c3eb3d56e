// ARIC (and the Ward baselines) against analytic illuminance, through irradianceWithMethod — the
// entry point of `smokevis illuminance --method aric` (issue 4: within 2%).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cache/render_methods.h"
#include "core/geometry.h"
#include "tests/common/test_scenes.h"

using namespace smokevis;
using namespace smokevis::testing;

namespace {
std::vector<SensorResult> sensorsWith(const std::string& method, const Scene& scene, const std::vector<Sensor>& sensors,
                                      int samples = 256) {
  RayTracer tracer(scene);
  RenderSettings rs;
  rs.seed = 3;
  CacheParams p;
  p.record_samples = samples;
  p.rho = 0.02;  // rho is the interpolation's relative accuracy: a 2% check needs rho <= 2%
  return irradianceWithMethod(method, scene, tracer, sensors, 1024, rs, p);
}

double ffParallelCorner(double a, double b, double h) {
  const double X = a / h, Y = b / h;
  const double sx = std::sqrt(1 + X * X), sy = std::sqrt(1 + Y * Y);
  return (X / sx * std::atan(Y / sx) + Y / sy * std::atan(X / sy)) / (2 * M_PI);
}
}  // namespace

TEST(AricAnalytic, IsotropicPointSourceOverAPlane) {
  Scene s;
  const uint32_t black = addMaterial(s, 0.0f);
  s.addQuad({-20, -20, 0}, {20, -20, 0}, {20, 20, 0}, {-20, 20, 0}, black);
  const double h = 2.0, I = 500.0;
  addPointLight(s, {0, 0, float(h)}, I);
  std::vector<Sensor> sensors;
  for (float x : {0.0f, 0.7f, 1.5f, 3.0f}) sensors.push_back({{x, 0.3f * x, 0}, {0, 0, 1}});
  for (const std::string m : {"aric", "mdic", "hmdic"}) {
    const auto res = sensorsWith(m, s, sensors);
    for (size_t i = 0; i < sensors.size(); ++i) {
      const Vec3 d = Vec3{0, 0, float(h)} - sensors[i].p;
      const double r = length(d), ref = I * h / (r * r * r);
      EXPECT_NEAR(res[i].lux, ref, 0.02 * ref) << m << " sensor " << i;
    }
  }
}

TEST(AricAnalytic, LambertianRectangleOverParallelPlane) {
  Scene s;
  const uint32_t black = addMaterial(s, 0.0f);
  s.addQuad({-20, -20, 0}, {20, -20, 0}, {20, 20, 0}, {-20, 20, 0}, black);
  const float a = 1.2f, b = 0.6f, h = 1.5f;
  const double L = 2000.0;
  addAreaLightQuad(s, {0, 0, h}, {0, b, h}, {a, b, h}, {a, 0, h}, L, black);
  const std::vector<Sensor> sensors = {{{0, 0, 0}, {0, 0, 1}}, {{0.4f, 0.2f, 0}, {0, 0, 1}}};
  const auto res = sensorsWith("aric", s, sensors);
  const double corner = M_PI * L * ffParallelCorner(a, b, h);
  EXPECT_NEAR(res[0].lux, corner, 0.02 * corner);
  const double x = 0.4, y = 0.2;
  const double interior = M_PI * L *
                          (ffParallelCorner(x, y, h) + ffParallelCorner(a - x, y, h) + ffParallelCorner(x, b - y, h) +
                           ffParallelCorner(a - x, b - y, h));
  EXPECT_NEAR(res[1].lux, interior, 0.02 * interior);
}

TEST(AricAnalytic, ClosedEnclosureFluxBalance) {
  // Area-averaged illuminance in a closed box of reflectance rho = Phi / (A (1 - rho)): the cache's
  // records carry every bounce (direct + indirect), so interpolated sensors must sum up to it.
  Scene s;
  const float rho = 0.5f;
  const uint32_t m = addMaterial(s, rho);
  const float L = 4.0f;
  addClosedBox(s, {0, 0, 0}, {L, L, L}, m);
  const double I = 100.0;
  addPointLight(s, {1.3f, 2.1f, 2.6f}, I);
  const double ref = 4 * M_PI * I / (6.0 * L * L * (1.0 - rho));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> U(0.0f, L);
  std::vector<Sensor> sensors;
  for (int i = 0; i < 1200; ++i) {
    const int face = i % 6, axis = face / 2;
    const bool hi = face % 2;
    Vec3 p, n;
    p[axis] = hi ? L : 0.0f;
    p[(axis + 1) % 3] = U(rng);
    p[(axis + 2) % 3] = U(rng);
    n[axis] = hi ? -1.0f : 1.0f;
    sensors.push_back({p, n});
  }
  nlohmann::json st;
  RayTracer tracer(s);
  RenderSettings rs;
  rs.seed = 1;
  CacheParams p;
  p.record_samples = 192;
  p.rho = 0.02;
  const auto res = irradianceWithMethod("aric", s, tracer, sensors, 1, rs, p, nullptr, &st);
  double sum = 0;
  for (const auto& r : res) {
    ASSERT_TRUE(std::isfinite(r.lux));
    sum += r.lux;
  }
  const double mean = sum / double(res.size());
  // The 1200 random sensors sample the area average with ~1.5% noise of their own (pt with 192
  // samples at the same points gives 25.79 vs 26.18): 3% bound.
  EXPECT_NEAR(mean, ref, 0.03 * ref) << "records " << st["records"];
  EXPECT_LT(st["records"].get<int>(), 1200) << "records must be shared between nearby sensors";
}
