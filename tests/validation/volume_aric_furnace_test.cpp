// Volume ARIC against analytic results: the white furnace (non-absorbing medium in a uniformly
// emitting enclosure, L = L_e everywhere), rendered from volume records alone.
#include <gtest/gtest.h>

#include "../cache/volume_test_scenes.h"
#include "cache/volume_cache.h"
#include "core/geometry.h"

namespace smokevis {
namespace {

// Mean pixel luminance within `tol` of L_e (cache seed `seed`).
void furnace(bool volume_source_gradients, double tol, uint64_t seed = 0) {
  Scene sc = testing::furnaceBox(2.0f, 1.0f, 10.0, 12);
  RayTracer tracer(sc);
  VolumeCacheParams p;
  p.record_samples = 256;
  p.direct_samples = 256;
  p.fill_stride = 2;
  p.volume_source_gradients = volume_source_gradients;
  p.seed = seed;
  VolumeCache cache(sc, tracer, p);
  tbb::task_arena arena(2);
  VolumeCacheStats st;
  cache.fill(sc.camera, arena, &st);
  ASSERT_GT(st.records, 0u);
  // every record's fluence is 4 pi L_e
  const double Le = photometric(sc.lights[0].spectrum);
  double mean_phi = 0;
  for (const auto& r : cache.records()) {
    ASSERT_TRUE(r.isFinite());
    // one record's Monte Carlo estimate (area-light samples of walls close by: 1/d^2 variance)
    EXPECT_NEAR(photometric(r.phi) / (4 * M_PI * Le), 1.0, 0.15);
    mean_phi += photometric(r.phi) / (4 * M_PI * Le) / double(cache.records().size());
  }
  std::printf("%zu records, mean fluence / (4 pi L_e) = %.4f\n", cache.records().size(), mean_phi);
  EXPECT_NEAR(mean_phi, 1.0, 0.03);
  RenderSettings rs;
  rs.spp = 4;
  const Image img = cache.render(sc.camera, rs, arena, {}, &st);
  double sum = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const double Y = photometric(img.at(x, y));
      ASSERT_TRUE(std::isfinite(Y));
      EXPECT_NEAR(Y / Le, 1.0, 0.1) << x << "," << y;
      sum += Y;
    }
  std::printf("mean pixel luminance / L_e = %.4f\n", sum / (img.width * img.height) / Le);
  EXPECT_NEAR(sum / (img.width * img.height) / Le, 1.0, tol);
  EXPECT_LT(double(st.render_misses), 0.01 * double(st.render_points));
}

// Volume-indirect sources frozen in the gradients: within 2% (measured -1.2%).
TEST(VolumeAricValidation, WhiteFurnaceFrozenVolumeSourcesWithin2Percent) { furnace(false, 0.02); }
// The default model (all three source kinds in the gradients, volume-indirect sources near P as a
// uniform ball, docs/method.md "near field"): within 2% for three cache seeds (measured -0.8%,
// -1.0%, -0.7%; -3.0%, -0.7%, -2.5% with point sources only).
TEST(VolumeAricValidation, WhiteFurnaceAllSourcesWithin2Percent) {
  for (uint64_t seed : {0, 1, 2}) {
    SCOPED_TRACE(seed);
    furnace(true, 0.02, seed);
  }
}

}  // namespace
}  // namespace smokevis
