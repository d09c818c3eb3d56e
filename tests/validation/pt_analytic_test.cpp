// Physics validations of the spectral path tracer against analytic results (literature.md §4.1,
// CIE 171:2006 TC 5.1-5.3 and 5.8), through the `irradianceWithMethod("pt")` entry point the
// `smokevis illuminance` command uses. Each check: |E - E_ref| < 1 % and a standard error small
// enough (< 0.3 %) that the 1 % bound means something.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cache/render_methods.h"
#include "core/geometry.h"
#include "core/integrator.h"
#include "tests/common/test_scenes.h"

using namespace smokevis;
using namespace smokevis::testing;

namespace {

std::vector<SensorResult> sensorsPt(const Scene& scene, const std::vector<Sensor>& sensors, int samples,
                                    uint64_t seed = 1) {
  RayTracer tracer(scene);
  RenderSettings rs;
  rs.seed = seed;
  return irradianceWithMethod("pt", scene, tracer, sensors, samples, rs, CacheParams{});
}

// Form factor from a differential area to a parallel rectangle a x b at height h, with the
// receiver's normal through one corner (literature.md §4.1; Howell's catalogue B-3).
double ffParallelCorner(double a, double b, double h) {
  const double X = a / h, Y = b / h;
  const double sx = std::sqrt(1 + X * X), sy = std::sqrt(1 + Y * Y);
  return (X / sx * std::atan(Y / sx) + Y / sy * std::atan(X / sy)) / (2 * M_PI);
}

// Lambert's polygon formula: irradiance at x (normal n) from a Lambertian polygon of luminance L
// entirely above x's tangent plane: E = (L / 2) |sum_i Theta_i (n . Gamma_i)|, Theta_i the angle
// subtended by edge i, Gamma_i the unit normal of the plane through x and the edge.
double lambertPolygonIlluminance(const std::vector<Vec3d>& poly, const Vec3d& x, const Vec3d& n, double L) {
  double s = 0;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Vec3d a = normalize(poly[i] - x), b = normalize(poly[(i + 1) % poly.size()] - x);
    const double theta = std::acos(std::clamp(dot(a, b), -1.0, 1.0));
    s += theta * dot(n, normalize(cross(a, b)));
  }
  return 0.5 * L * std::fabs(s);
}

void expectWithinOnePercent(const SensorResult& r, double ref, const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_TRUE(std::isfinite(r.lux));
  EXPECT_NEAR(r.lux, ref, 0.01 * ref) << "lux " << r.lux << " vs analytic " << ref;
  EXPECT_LE(r.lux_stderr, 0.003 * ref) << "standard error too large for a 1% check";
}

}  // namespace

TEST(Validation, FormFactorReferencesAgree) {
  // The two analytic references used below agree with each other (guards the reference itself).
  const double a = 1.3, b = 0.7, h = 1.1, L = 1000;
  const double corner = M_PI * L * ffParallelCorner(a, b, h);
  const double lambert = lambertPolygonIlluminance({{0, 0, h}, {0, b, h}, {a, b, h}, {a, 0, h}}, {0, 0, 0}, {0, 0, 1}, L);
  EXPECT_NEAR(corner, lambert, 1e-9 * corner);
}

TEST(Validation, IsotropicPointSourceInverseSquareCosineLaw) {
  Scene s;
  const uint32_t black = addMaterial(s, 0.0f);
  s.addQuad({-20, -20, 0}, {20, -20, 0}, {20, 20, 0}, {-20, 20, 0}, black);
  const double I = 250.0, h = 2.5;
  addPointLight(s, {0, 0, float(h)}, I);
  std::vector<Sensor> sensors = {{{0, 0, 0}, {0, 0, 1}}, {{1, 0, 0}, {0, 0, 1}}, {{2, 1.5f, 0}, {0, 0, 1}},
                                 {{-4, 3, 0}, {0, 0, 1}}, {{0, 0, 1.0f}, {0, 0, 1}}, {{0, -1, 1.5f}, {0, 1, 0}}};
  const auto res = sensorsPt(s, sensors, 16);
  for (size_t i = 0; i < sensors.size(); ++i) {
    const Vec3d p(sensors[i].p), n(sensors[i].n), l(0, 0, h);
    const Vec3d d = l - p;
    const double r = length(d);
    const double ref = I * dot(n, d / r) / (r * r);  // E = I cos(theta) / d^2
    expectWithinOnePercent(res[i], ref, "sensor " + std::to_string(i));
  }
}

// The rendered luminance of a Lambertian plane under an isotropic point source, through the camera
// path (renderPathTraced, what `smokevis render --method pt` runs): L = rho/pi * I cos(theta) / d^2
// at every pixel, nothing else lit (the plane sees only black sky), so the path tracer's one
// light sample per bounce is exact up to the pixel's footprint: each pixel against the value where
// its centre ray meets the plane (a narrow view, 0.5 degrees from 4 m, 4.4 mm pixels: L varies by
// 0.2 % across one, linearly, which its stratified samples average out); checked at 0.5 %.
TEST(Validation, RenderedLuminanceOfALambertianPlaneUnderAPointSource) {
  for (const float rho : {0.5f, 0.8f}) {
    for (const Vec3 at : {Vec3{0, 0, 0}, Vec3{1.5f, -0.8f, 0}}) {
      Scene s;
      const uint32_t m = addMaterial(s, rho);
      s.addQuad({-20, -20, 0}, {20, -20, 0}, {20, 20, 0}, {-20, 20, 0}, m);
      const double I = 300.0, h = 2.0;
      addPointLight(s, {0, 0, float(h)}, I);
      s.camera.position = at + Vec3{0.3f, 0.2f, 4.0f};
      s.camera.look_at = at;
      s.camera.up = {0, 1, 0};
      s.camera.vfov_degrees = 0.5f;
      s.camera.width = s.camera.height = 8;
      RayTracer tracer(s);
      RenderSettings rs;
      rs.spp = 4;
      rs.seed = 5;
      const Image img = renderPathTraced(s, tracer, s.camera, rs, nullptr);
      for (int y = 0; y < s.camera.height; ++y)
        for (int x = 0; x < s.camera.width; ++x) {
          // The analytic value where the pixel's centre ray meets the plane z = 0.
          const Ray ray = s.camera.generateRay(float(x) + 0.5f, float(y) + 0.5f);
          const Vec3d p = Vec3d(ray.o) + Vec3d(ray.d) * (-double(ray.o.z) / double(ray.d.z));
          const Vec3d d = Vec3d(0, 0, h) - p;
          const double r = length(d);
          const double ref = rho / M_PI * I * (d.z / r) / (r * r);  // cd/m2
          EXPECT_NEAR(photometric(img.at(x, y)), ref, 0.005 * ref)
              << "rho " << rho << " pixel " << x << "," << y;
        }
    }
  }
}

TEST(Validation, LambertianRectangleOverParallelPlane) {
  Scene s;
  const uint32_t black = addMaterial(s, 0.0f);
  s.addQuad({-20, -20, 0}, {20, -20, 0}, {20, 20, 0}, {-20, 20, 0}, black);
  const float a = 1.2f, b = 0.6f, h = 1.5f;
  const double L = 2000.0;  // cd/m^2
  addAreaLightQuad(s, {0, 0, h}, {0, b, h}, {a, b, h}, {a, 0, h}, L, black);  // facing -z
  // Corner, interior (sum of four corner-aligned rectangles) and outside points.
  const std::vector<Sensor> sensors = {{{0, 0, 0}, {0, 0, 1}}, {{0.4f, 0.2f, 0}, {0, 0, 1}}, {{-0.8f, 1.1f, 0}, {0, 0, 1}}};
  const auto res = sensorsPt(s, sensors, 1 << 16);
  expectWithinOnePercent(res[0], M_PI * L * ffParallelCorner(a, b, h), "corner");
  const double x = 0.4, y = 0.2;
  const double interior = M_PI * L *
                          (ffParallelCorner(x, y, h) + ffParallelCorner(a - x, y, h) + ffParallelCorner(x, b - y, h) +
                           ffParallelCorner(a - x, b - y, h));
  expectWithinOnePercent(res[1], interior, "interior (four quadrants)");
  const std::vector<Vec3d> poly = {{0, 0, h}, {0, b, h}, {a, b, h}, {a, 0, h}};
  expectWithinOnePercent(res[2], lambertPolygonIlluminance(poly, {-0.8, 1.1, 0}, {0, 0, 1}, L), "outside (Lambert)");
}

TEST(Validation, LambertianRectangleOverPerpendicularPlane) {
  // Emitter in the vertical plane x = d, spanning y in [y0, y1], z in [0, c], facing -x; receivers
  // on the floor z = 0 (normal +z), whose horizon the emitter touches along its lower edge.
  Scene s;
  const uint32_t black = addMaterial(s, 0.0f);
  const float d = 1.0f, y0 = -0.5f, y1 = 0.7f, c = 0.9f;
  const double L = 1500.0;
  s.addQuad({-20, -20, 0}, {20, -20, 0}, {20, 20, 0}, {-20, 20, 0}, black);
  addAreaLightQuad(s, {d, y0, 0}, {d, y0, c}, {d, y1, c}, {d, y1, 0}, L, black);
  const std::vector<Sensor> sensors = {{{0, 0, 0}, {0, 0, 1}}, {{0.5f, 0.6f, 0}, {0, 0, 1}}, {{-1.0f, -0.5f, 0}, {0, 0, 1}}};
  const auto res = sensorsPt(s, sensors, 1 << 16);
  const std::vector<Vec3d> poly = {{d, y0, 0}, {d, y0, c}, {d, y1, c}, {d, y1, 0}};
  for (size_t i = 0; i < sensors.size(); ++i) {
    const double ref = lambertPolygonIlluminance(poly, Vec3d(sensors[i].p), {0, 0, 1}, L);
    expectWithinOnePercent(res[i], ref, "sensor " + std::to_string(i));
  }
  // Cross-check of the reference with the differential-element-to-perpendicular-rectangle formula
  // (element on the floor, on the line through the foot of a rectangle corner): split at y = 0
  // into two rectangles of widths w with a corner above the element's foot (d, 0, 0):
  // F = (1/2pi)(atan(1/Y) - Y/sqrt(X^2+Y^2) atan(1/sqrt(X^2+Y^2))), X = c/w, Y = d/w.
  auto ffPerp = [&](double w) {
    const double X = c / w, Y = d / w, r = std::sqrt(X * X + Y * Y);
    return (std::atan(1 / Y) - Y / r * std::atan(1 / r)) / (2 * M_PI);
  };
  const double ref0 = M_PI * L * (ffPerp(-y0) + ffPerp(y1));
  EXPECT_NEAR(lambertPolygonIlluminance(poly, {0, 0, 0}, {0, 0, 1}, L), ref0, 1e-6 * ref0);
}

namespace {
// Closed box with uniform reflectance rho and an isotropic point source of flux Phi = 4 pi I: the
// area-averaged illuminance is Phi / (A (1 - rho)) (flux balance, CIE 171 TC 5.8). Estimated with
// one irradiance sample at each of N uniformly random points on the walls, so the sample mean is
// unbiased for the area average and its standard error is std / sqrt(N).
void enclosureCheck(float rho, int n_points) {
  Scene s;
  const uint32_t m = addMaterial(s, rho);
  const float L = 4.0f;
  addClosedBox(s, {0, 0, 0}, {L, L, L}, m);
  const double I = 100.0;
  addPointLight(s, {1.3f, 2.1f, 2.6f}, I);
  const double A = 6.0 * L * L, phi = 4 * M_PI * I;
  const double ref = phi / (A * (1.0 - rho));
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<float> U(0.0f, L);
  std::vector<Sensor> sensors(n_points);
  for (int i = 0; i < n_points; ++i) {
    const int face = i % 6;
    const float u = U(rng), v = U(rng);
    const int axis = face / 2;
    const bool hi = face % 2;
    Vec3 p, n;
    p[axis] = hi ? L : 0.0f;
    p[(axis + 1) % 3] = u;
    p[(axis + 2) % 3] = v;
    n[axis] = hi ? -1.0f : 1.0f;
    sensors[i] = {p, n};
  }
  const auto res = sensorsPt(s, sensors, 1);
  double sum = 0, sum2 = 0;
  for (const auto& r : res) {
    ASSERT_TRUE(std::isfinite(r.lux));
    sum += r.lux;
    sum2 += r.lux * r.lux;
  }
  const double mean = sum / n_points;
  const double sd = std::sqrt(std::max(0.0, sum2 / n_points - mean * mean));
  const double se = sd / std::sqrt(double(n_points));
  EXPECT_NEAR(mean, ref, 0.01 * ref) << "rho " << rho << ": mean " << mean << " vs " << ref << " (se " << se << ")";
  EXPECT_LT(se, 0.003 * ref) << "standard error too large for a 1% check";
}
}  // namespace

TEST(Validation, ClosedEnclosureFluxBalanceRho05) { enclosureCheck(0.5f, 1 << 16); }
TEST(Validation, ClosedEnclosureFluxBalanceRho09) { enclosureCheck(0.9f, 1 << 17); }

TEST(Validation, PointSourceFarFromOrigin) {
  // The same inverse-square law at site coordinates of 1e5 m (float ULP there: 7.8 mm): a plane
  // with a wall casting a shadow; rays offset per Waechter & Binder neither self-intersect nor leak.
  Scene s;
  const uint32_t black = addMaterial(s, 0.0f);
  const float X = 1.0e5f, Y = 1.0e5f;
  s.addQuad({X - 20, Y - 20, 0}, {X + 20, Y - 20, 0}, {X + 20, Y + 20, 0}, {X - 20, Y + 20, 0}, black);
  s.addQuad({X + 3, Y - 20, 0}, {X + 3, Y + 20, 0}, {X + 3, Y + 20, 5}, {X + 3, Y - 20, 5}, black);  // wall at x = X+3
  const Vec3 light{X, Y, 2.0f};
  addPointLight(s, light, 100.0);
  const std::vector<Sensor> sensors = {{{X + 1, Y, 0}, {0, 0, 1}},    {{X - 2, Y + 1, 0}, {0, 0, 1}},
                                       {{X + 2.5f, Y, 1}, {-1, 0, 0}}, {{X + 5, Y, 0}, {0, 0, 1}},
                                       {{X, Y + 0.5f, 0.0f}, {0, 0, 1}}};
  const auto res = sensorsPt(s, sensors, 8);
  for (size_t i = 0; i < sensors.size(); ++i) {
    const Vec3d p(sensors[i].p), n(sensors[i].n), l(light);
    const Vec3d d = l - p;
    const double r = length(d);
    const double ref = i == 3 ? 0.0 : 100.0 * dot(n, d / r) / (r * r);  // sensor 3 is behind the wall
    SCOPED_TRACE(i);
    EXPECT_NEAR(res[i].lux, ref, 0.01 * std::max(ref, 1.0));
  }
}
