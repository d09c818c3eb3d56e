#include "core/integrator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "core/sampler.h"
#include "tests/common/test_scenes.h"

using namespace smokevis;
using namespace smokevis::testing;

TEST(Integrator, CosineSamplingIsOnTheHemisphere) {
  Sampler s(0);
  double mean_cos = 0;
  const int N = 4096;
  for (int i = 0; i < N; ++i) {
    s.startStream(1, uint32_t(i));
    const Vec3 w = sampleCosineHemisphere(s.get2D());
    EXPECT_NEAR(length(w), 1.0f, 1e-5f);
    EXPECT_GE(w.z, 0.0f);
    mean_cos += w.z;
  }
  EXPECT_NEAR(mean_cos / N, 2.0 / 3.0, 2e-3);  // E[cos] under cos/pi
}

TEST(Integrator, CosineSamplingIsTheConcentricMapping) {
  // The inline sin/cos polynomials give Shirley & Chiu's concentric map (computed here with libm's
  // sin/cos) to float precision, in every wedge and at the wedge boundaries.
  double worst = 0;
  for (int i = 0; i <= 256; ++i)
    for (int j = 0; j <= 256; ++j) {
      const Vec2 u{std::min(float(i) / 256.0f, 0.99999994f), std::min(float(j) / 256.0f, 0.99999994f)};
      const double a = 2.0 * u.x - 1.0, b = 2.0 * u.y - 1.0;
      if (a == 0 && b == 0) continue;
      const bool wa = std::fabs(a) > std::fabs(b);
      const double r = wa ? a : b, phi = wa ? (kPi / 4) * (b / a) : kPi / 2 - (kPi / 4) * (a / b);
      const Vec3 w = sampleCosineHemisphere(u);
      worst = std::max({worst, std::fabs(w.x - r * std::cos(phi)), std::fabs(w.y - r * std::sin(phi))});
    }
  EXPECT_LT(worst, 1e-6);
}

TEST(Integrator, FurnaceEnclosureRadianceIsEmissionOverOneMinusRho) {
  // Closed box whose every wall emits L_e and reflects rho: L = L_e / (1 - rho) everywhere
  // (literature.md §4.2 surface furnace), seen by the camera.
  Scene s;
  const float rho = 0.6f;
  const uint32_t m = addMaterial(s, rho);
  addClosedBox(s, {0, 0, 0}, {1, 1, 1}, m);
  Light l;
  l.kind = LightKind::Area;
  l.spectrum = Spectrum(0.01f);
  l.tri_begin = 0;
  l.tri_count = uint32_t(s.mesh.triangles.size());
  s.lights.push_back(l);
  for (auto& t : s.mesh.light) t = 0;
  s.camera.position = {0.5f, 0.5f, 0.5f};
  s.camera.look_at = {0.5f, 0.5f, 0.0f};
  s.camera.width = s.camera.height = 8;
  RayTracer rt(s);
  RenderSettings rs;
  rs.spp = 256;
  RenderStats st;
  const Image img = renderPathTraced(s, rt, s.camera, rs, &st);
  double mean = 0;
  for (const auto& p : img.pixels) mean += p[10];
  mean /= double(img.pixels.size());
  EXPECT_NEAR(mean, 0.01 / (1 - rho), 0.01 * 0.01 / (1 - rho));
  EXPECT_EQ(st.nonfinite_rejected, 0u);
  EXPECT_GT(st.rays, uint64_t(64 * 256));
}

TEST(Integrator, BitIdenticalForOneAndTwoThreads) {
  const Scene s = smallCornellLikeBox(24, 20);
  RayTracer rt(s);
  RenderSettings rs;
  rs.spp = 8;
  rs.seed = 77;
  RenderStats a, b;
  rs.threads = 1;
  const Image i1 = renderPathTraced(s, rt, s.camera, rs, &a);
  rs.threads = 2;
  const Image i2 = renderPathTraced(s, rt, s.camera, rs, &b);
  ASSERT_EQ(i1.pixels.size(), i2.pixels.size());
  EXPECT_EQ(std::memcmp(i1.pixels.data(), i2.pixels.data(), i1.pixels.size() * sizeof(Spectrum)), 0);
  EXPECT_EQ(a.rays, b.rays);
  // ... and so are the EXR files.
  const auto dir = std::filesystem::temp_directory_path();
  const std::string f1 = (dir / "smokevis_det1.exr").string(), f2 = (dir / "smokevis_det2.exr").string();
  writeSpectralExr(i1, f1);
  writeSpectralExr(i2, f2);
  std::ifstream s1(f1, std::ios::binary), s2(f2, std::ios::binary);
  const std::string c1((std::istreambuf_iterator<char>(s1)), {}), c2((std::istreambuf_iterator<char>(s2)), {});
  EXPECT_EQ(c1, c2);
  std::filesystem::remove(f1);
  std::filesystem::remove(f2);
  // A different seed gives a different image.
  rs.seed = 78;
  const Image i3 = renderPathTraced(s, rt, s.camera, rs, nullptr);
  EXPECT_NE(std::memcmp(i1.pixels.data(), i3.pixels.data(), i1.pixels.size() * sizeof(Spectrum)), 0);
}

TEST(Integrator, NoNaNOrInfOnDegenerateInput) {
  // Zero-area emitters, a light on a surface, a point light inside a wall, coincident faces,
  // a camera looking along a wall: every pixel must stay finite.
  Scene s = smallCornellLikeBox(16, 16);
  const uint32_t white = 0;
  const int32_t id = int32_t(s.lights.size());
  Light deg;
  deg.kind = LightKind::Area;
  deg.spectrum = Spectrum(100.0f);
  deg.tri_begin = s.addTriangles({{0.2f, 0.5f, 0.5f}, {0.2f, 0.5f, 0.5f}, {0.3f, 0.5f, 0.5f}}, {Triangle{{0, 1, 2}}}, white, id, 0);
  deg.tri_count = 1;
  s.lights.push_back(deg);
  addPointLight(s, {0.0f, 0.5f, 0.5f}, 10.0);                   // exactly on the left wall
  addPointLight(s, {0.5f, 0.3f, 0.45f}, 10.0);                  // exactly on the block top
  s.addQuad({0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, white);  // coincident with the back wall
  RayTracer rt(s);
  RenderSettings rs;
  rs.spp = 16;
  RenderStats st;
  const Image img = renderPathTraced(s, rt, s.camera, rs, &st);
  for (const auto& p : img.pixels) ASSERT_TRUE(p.isFinite());
  EXPECT_EQ(st.nonfinite_rejected, 0u);
  // Irradiance probes on the light's own position, on edges and corners.
  const PathTracer pt(s, rt);
  Sampler smp(1);
  uint64_t rays = 0;
  for (const Vec3& p : {Vec3{0, 0, 0}, Vec3{0.8f, 0.8f, 0.8f}, Vec3{1, 1, 1}, Vec3{0.5f, 0.999f, 0.5f}}) {
    for (uint32_t i = 0; i < 64; ++i) {
      smp.startStream(3, i);
      ASSERT_TRUE(pt.irradianceSample(p, {0, 1, 0}, smp, &rays).isFinite());
    }
  }
}

TEST(Integrator, ProgressIsReportedAndCancellationStops) {
  const Scene s = smallCornellLikeBox(64, 64);
  RayTracer rt(s);
  RenderSettings rs;
  rs.spp = 1;
  int calls = 0;
  double last = 0;
  renderPathTraced(s, rt, s.camera, rs, nullptr, [&](double f) {
    ++calls;
    last = f;
    return true;
  });
  EXPECT_EQ(calls, 16);
  EXPECT_DOUBLE_EQ(last, 1.0);
  int calls2 = 0;
  rs.threads = 1;
  renderPathTraced(s, rt, s.camera, rs, nullptr, [&](double) { return ++calls2 < 3; });
  EXPECT_EQ(calls2, 3);
}
