// AricCache::createRecord's value-only evaluation (what the spatio-temporal photometric checks
// compare): the same irradiance, bit for bit, as the full record, without its zone fits.
#include "cache/aric_cache.h"

#include <gtest/gtest.h>

#include <cstring>

#include "core/geometry.h"
#include "core/integrator.h"
#include "volume_test_scenes.h"

namespace smokevis {
namespace {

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
