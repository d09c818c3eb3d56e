// The tile loop's edge samples (core/tile_renderer.h, docs/method.md "Edge samples"): a synthetic
// "emitter" covering part of a pixel column, where the exact pixel value is the covered fraction's
// mix of the two radiances.
#include <gtest/gtest.h>

#include <cmath>

#include "core/tile_renderer.h"

using namespace smokevis;

namespace {

constexpr float kEdgeX = 10.3f;            // the emitter's outline: image x < 10.3 is the emitter
constexpr float kBright = 100.0f, kDim = 1.0f;

Camera stripCamera() {
  Camera c;
  c.width = 32;
  c.height = 8;
  return c;
}

Image renderStrip(int spp, int edge_spp, int threads, TileCounters* tc) {
  const Camera cam = stripCamera();
  RenderSettings rs;
  rs.spp = spp;
  rs.edge_spp = edge_spp;
  rs.seed = 3;
  tbb::task_arena arena(threads);
  return renderTileLoop(cam, rs, arena, {}, tc, [](int x, int y, int s, Sampler& sampler, TileCounters& c, Spectrum* L) {
    sampler.startPixelSample(x, y, uint32_t(s));
    const float X = float(x) + sampler.get2D().x;
    c.emitter = X < kEdgeX;
    *L = Spectrum(c.emitter ? kBright : kDim);
    return true;
  });
}

}  // namespace

TEST(EdgeSamples, AutomaticCountIsSixteenTimesSppUpTo1024AndNeverBelowSpp) {
  RenderSettings rs;
  rs.spp = 4;
  EXPECT_EQ(edgeSamplesPerPixel(rs), 64);
  rs.spp = 100;
  EXPECT_EQ(edgeSamplesPerPixel(rs), 1024);
  rs.spp = 2000;
  EXPECT_EQ(edgeSamplesPerPixel(rs), 2000);
  rs.edge_spp = 0;
  EXPECT_EQ(edgeSamplesPerPixel(rs), 2000);
  rs.spp = 16;
  rs.edge_spp = 10;
  EXPECT_EQ(edgeSamplesPerPixel(rs), 16);
  rs.edge_spp = 300;
  EXPECT_EQ(edgeSamplesPerPixel(rs), 300);
}

TEST(EdgeSamples, OutlinePixelsConvergeToTheirCoverageAndNoOtherPixelChanges) {
  TileCounters plain, edged;
  const Image a = renderStrip(4, 0, 1, &plain);
  const Image b = renderStrip(4, 256, 1, &edged);
  const float exact = 0.3f * kBright + 0.7f * kDim;  // pixel column 10: 30 % covered
  for (int y = 0; y < 8; ++y) {
    EXPECT_NEAR(b.at(10, y)[0], exact, 0.02f * exact) << "row " << y;
    // the outline's neighbours are edge pixels too; whole-pixel coverage stays exact
    EXPECT_EQ(b.at(9, y)[0], kBright);
    EXPECT_EQ(b.at(11, y)[0], kDim);
    for (int x = 0; x < 32; ++x)
      if (x < 9 || x > 11) {
        EXPECT_EQ(a.at(x, y)[0], b.at(x, y)[0]) << x << "," << y;
      }
  }
  // 4 samples cannot resolve 30 % coverage: some row of the plain render is off by > 10 %.
  double worst = 0;
  for (int y = 0; y < 8; ++y) worst = std::max(worst, std::fabs(double(a.at(10, y)[0]) - exact) / exact);
  EXPECT_GT(worst, 0.1);
  EXPECT_EQ(plain.edge_pixels, 0u);
  EXPECT_EQ(edged.edge_pixels, 3u * 8u);  // columns 9, 10, 11
  EXPECT_EQ(edged.edge_samples, 3u * 8u * (256u - 4u));
}

TEST(EdgeSamples, SameImageForOneAndTwoThreads) {
  TileCounters c1, c2;
  const Image a = renderStrip(2, 64, 1, &c1);
  const Image b = renderStrip(2, 64, 2, &c2);
  for (size_t i = 0; i < a.pixels.size(); ++i) EXPECT_EQ(a.pixels[i][0], b.pixels[i][0]) << i;
  EXPECT_EQ(c1.edge_samples, c2.edge_samples);
}

TEST(EdgeSamples, RenderWithoutEmitterReportsHasNoSecondPass) {
  TileCounters tc;
  const Camera cam = stripCamera();
  RenderSettings rs;
  rs.spp = 4;  // automatic edge samples, but the sample function never reports an emitter
  tbb::task_arena arena(1);
  int calls = 0;
  renderTileLoop(cam, rs, arena, {}, &tc, [&](int, int, int, Sampler&, TileCounters&, Spectrum* L) {
    ++calls;
    *L = Spectrum(1.0f);
    return true;
  });
  EXPECT_EQ(calls, 32 * 8 * 4);
  EXPECT_EQ(tc.edge_pixels, 0u);
}
