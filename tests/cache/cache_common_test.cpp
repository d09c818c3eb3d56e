// cache/cache_common.h: the pixels near emitters that the caches' benchmarks and tests leave out.
#include "cache/cache_common.h"

#include <gtest/gtest.h>

#include "tests/common/test_scenes.h"

namespace smokevis {
namespace {

TEST(CacheCommon, PixelsNearEmittersMarkTheLightAndTwoPixelsAroundIt) {
  const Scene s = testing::smallCornellLikeBox(32, 32);
  const RayTracer tracer(s);
  const std::vector<uint8_t> near = pixelsNearEmitters(tracer, s.camera);
  ASSERT_EQ(near.size(), size_t(32 * 32));
  int sees = 0, marked = 0;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      SurfaceHit h;
      const bool light = tracer.intersect(s.camera.generateRay(x + 0.5f, y + 0.5f), &h) && h.light >= 0;
      sees += light;
      marked += near[size_t(y) * 32 + x];
      if (light) {  // the pixel and its neighbours within 2 pixels are marked
        EXPECT_EQ(near[size_t(y) * 32 + x], 1);
        if (x >= 2) {
          EXPECT_EQ(near[size_t(y) * 32 + x - 2], 1);
        }
      }
    }
  ASSERT_GT(sees, 0) << "the test view must see the light";
  EXPECT_GT(marked, sees);        // the margin
  EXPECT_LT(marked, 32 * 32 / 2);  // and not the whole image
  // Without a margin exactly the pixels that see the light.
  const std::vector<uint8_t> exact = pixelsNearEmitters(tracer, s.camera, 0);
  int n0 = 0;
  for (uint8_t v : exact) n0 += v;
  EXPECT_EQ(n0, sees);
}

}  // namespace
}  // namespace smokevis
