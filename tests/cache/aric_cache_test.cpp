// AricCache::createRecord: a whole record (samples, equivalent sources, axis fits, rho test) near
// an isotropic point light against the exact irradiance over its zone; and the value-only
// evaluation (what the spatio-temporal photometric checks compare): the same irradiance, bit for
// bit, as the full record, without its zone fits.
#include "cache/aric_cache.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/geometry.h"
#include "core/integrator.h"
#include "tests/common/test_scenes.h"
#include "volume_test_scenes.h"

namespace smokevis {
namespace {

// Issue 4's gradient test through the record the cache builds and the value the render
// interpolates (aricExtrapolate: the translational model between the sector's two axes with tau,
// and the rotational one): a record on a black plane under an isotropic point light, E = I cos / r^2
// exact (no indirect light). Within 1 % over every axis and between the axes, the second-order
// model ahead of the first-order one, and tilted normals within 1 %.
TEST(AricCache, ARecordNearAPointLightMatchesTheExactIrradianceOverItsZone) {
  Scene sc;
  const uint32_t black = testing::addMaterial(sc, 0.0f);
  sc.addQuad({-20, -20, 0}, {20, -20, 0}, {20, 20, 0}, {-20, 20, 0}, black);
  const double I = 500.0;
  const Vec3 light{0, 0, 2.0f};
  testing::addPointLight(sc, light, I);
  const RayTracer tracer(sc);
  AricSettings s;
  s.rho = 0.01f;  // the model may depart from the sources by 1 % before an axis is cut
  s.rmax = 0.6f;
  s.samples = 64;
  const AricCache cache(sc, s);
  const PathTracer pt(sc, tracer, 0.0f);
  const auto exact = [&](const Vec3& p, const Vec3& n) {
    const Vec3 d = light - p;
    const double r = length(d);
    return I * std::max(0.0, double(dot(n, d)) / r) / (r * r);
  };
  const Vec3 up{0, 0, 1};
  for (const Vec3 x : {Vec3{0.7f, 0.2f, 0}, Vec3{1.6f, -0.9f, 0}}) {
    AricRecord R;
    AricCreateStats st;
    ASSERT_TRUE(cache.createRecord(sc, pt, x, up, 11, 0.05f, &R, &st));
    EXPECT_NEAR(photometric(R.E), exact(x, up), 1e-4 * exact(x, up));
    AricRecord first = R;  // the first-order model of the same record
    for (Spectrum& g : first.G2) g = Spectrum(0.0f);
    double err2 = 0, err1 = 0, cut = 0;
    for (int k = 0; k < kAricAxes; ++k) {
      cut = std::max(cut, double(s.rmax - R.len[k]));
      for (int half = 0; half < 2; ++half) {  // along axis k, then half-way to axis k + 1
        const float th = (float(k) + 0.5f * float(half)) * kAricBeta;
        const Vec3 dir = R.u * std::cos(th) + R.v * std::sin(th);
        const float reach = 0.999f * zoneRadius(R.len, th);
        for (int j = 1; j <= 20; ++j) {
          const Vec3 p = x + dir * (reach * float(j) / 20.0f);
          const double e = exact(p, up);
          err2 = std::max(err2, std::fabs(photometric(aricExtrapolate(R, p, up)) - e) / e);
          err1 = std::max(err1, std::fabs(photometric(aricExtrapolate(first, p, up)) - e) / e);
        }
      }
      // Rotational: the normal tilted towards axis k, up to alpha_max, at the record.
      for (int j = 1; j <= 10; ++j) {
        const float a = s.alpha_max * float(j) / 10.0f;
        const Vec3 n = normalize(up * std::cos(a) + R.axis(k) * std::sin(a));
        const double e = exact(x, n);
        EXPECT_NEAR(photometric(aricExtrapolate(R, x, n)), e, 0.01 * e) << "axis " << k << " alpha " << a;
      }
    }
    EXPECT_LT(err2, 0.01) << "x " << x.x;
    EXPECT_LT(err2, err1) << "x " << x.x;
    EXPECT_GT(*std::min_element(R.len, R.len + kAricAxes), 0.3f) << "the zone is large enough to test a model over it";
    EXPECT_GT(cut, 0.0) << "the rho test cut some axis short of r_max, where the model would depart by more than rho";
  }
}

TEST(AricCache, ValueOnlyRecordHasTheFullRecordsIrradianceAndCostsFewerRays) {
  // A grey room in haze, records on the floor and on a wall, lit by the lamp and the medium.
  const Scene sc = testing::mediumRoomBlack(8, 0.45f, 0.5f, 0.5f);
  const RayTracer tracer(sc);
  AricSettings s;
  s.samples = 64;
  s.direct_samples = 8;
  s.rmax = 1.0f;
  const AricCache cache(sc, s);
  const PathTracer pt(sc, tracer, 0.0f);
  const Vec3 pts[2][2] = {{{2.0f, 0.0f, 2.0f}, {0, 1, 0}}, {{0.0f, 1.0f, 2.0f}, {1, 0, 0}}};
  for (int i = 0; i < 2; ++i) {
    AricRecord full, value;
    AricCreateStats sf, sv;
    ASSERT_TRUE(cache.createRecord(sc, pt, pts[i][0], pts[i][1], 7 + i, 0.05f, &full, &sf));
    ASSERT_TRUE(cache.createRecord(sc, pt, pts[i][0], pts[i][1], 7 + i, 0.05f, &value, &sv, true));
    ASSERT_GT(photometric(full.E), 0.0);
    EXPECT_EQ(std::memcmp(&full.E, &value.E, sizeof(Spectrum)), 0) << i;
    EXPECT_EQ(full.E_stderr_lux, value.E_stderr_lux) << i;
    EXPECT_TRUE(value.isFinite());
    EXPECT_LT(sv.rays, sf.rays) << i;  // no geometry rays, no rho-test shadow rays
  }
}

}  // namespace
}  // namespace smokevis
