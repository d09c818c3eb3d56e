// cache/cache_common.h: the pixels near emitters that the caches' benchmarks and tests leave out;
// no records on black surfaces.
#include "cache/cache_common.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "cache/cache_state.h"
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

// A black surface's radiance is its emission: no surface cache places a camera record on it, and its
// pixels are exactly black; ARIC's render does not look one up there (which would count misses,
// the wall having no records); the other walls are lit.
TEST(CacheCommon, NoRecordsOnBlackSurfaces) {
  Scene s = testing::smallCornellLikeBox(16, 16);
  s.materials[1].reflectance = Spectrum(0.0f);  // the red wall, x = 0, only it
  const RayTracer tracer(s);
  tbb::task_arena arena(2);
  CacheParams p;
  p.record_samples = 64;
  RenderSettings rs;
  rs.spp = 2;
  int on_wall = 0, lit = 0;
  std::vector<int> wall_pixels;
  for (int pix = 0; pix < 16 * 16; ++pix) {
    SurfaceHit h;
    if (tracer.intersect(s.camera.generateRay(float(pix % 16) + 0.5f, float(pix / 16) + 0.5f), &h) && h.material == 1 &&
        h.p.x < 1e-3f)
      wall_pixels.push_back(pix);
  }
  ASSERT_GT(wall_pixels.size(), 10u) << "the view must see the black wall";
  // expect_no_misses: ARIC (the Ward caches may miss elsewhere in the image).
  auto check = [&](const char* name, const auto& records, const Image& img, const CacheRenderStats& st,
                   bool expect_no_misses) {
    ASSERT_GT(records.size(), 0u) << name;
    for (const auto& R : records) on_wall += R.p.x < 1e-3f;
    EXPECT_EQ(on_wall, 0) << name << ": a record on the black wall";
    if (expect_no_misses) {
      EXPECT_EQ(st.misses, 0u) << name;
    }
    for (int pix : wall_pixels) {
      // Interior pixels only: an edge pixel's samples may also hit the neighbouring walls.
      const int x = pix % 16, y = pix / 16;
      bool interior = true;
      for (int q : {pix - 1, pix + 1, pix - 16, pix + 16})
        interior = interior && std::find(wall_pixels.begin(), wall_pixels.end(), q) != wall_pixels.end();
      if (interior) {
        EXPECT_EQ(photometric(img.at(x, y)), 0.0) << name << " pixel " << x << "," << y;
      }
    }
    for (const Spectrum& L : img.pixels) lit += photometric(L) > 0;
    EXPECT_GT(lit, 16 * 16 / 2) << name;
  };
  {
    AricCache c(s, aricSettingsFor(s, p, 3));
    AricCreateStats cs;
    c.fillFromCamera(s, tracer, s.camera, arena, &cs);
    c.fillFromRenderSamples(s, tracer, s.camera, rs, arena, &cs);
    CacheRenderStats st;
    check("aric", c.records(), c.render(s, tracer, s.camera, rs, arena, &st), st, true);
  }
  for (WardVariant v : {WardVariant::MDIC, WardVariant::HMDIC}) {
    on_wall = lit = 0;
    WardCache c(s, wardSettingsFor(s, p, 3, v));
    uint64_t rays = 0;
    c.fillFromCamera(s, tracer, s.camera, arena, &rays);
    c.fillFromRenderSamples(s, tracer, s.camera, rs, arena, &rays);
    CacheRenderStats st;
    check(v == WardVariant::MDIC ? "mdic" : "hmdic", c.records(), c.render(s, tracer, s.camera, rs, arena, &st), st,
          false);
  }
}

}  // namespace
}  // namespace smokevis
