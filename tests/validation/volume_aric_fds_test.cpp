// `--method aric` on real FDS smoke (the bundled FDS 6.9.1 corridor at t = 60 s: soot sigma_t 8-10
// /m, albedo 0.3, luminaires at optical depth 5-10 from the camera) against the volumetric path
// tracer (`pt`, core/volpath), at a size a test can afford (issue 7). What a user relies on: every
// record and pixel finite, the medium the camera sees covered by records, and the image's
// brightness where the path tracer puts it.
//
// The path tracer is far from converged per pixel here (ratio-tracking roulette on its shadow rays
// makes most samples 0 and a few huge: two 4096-spp images differ by a relRMSE of 1.8 at 32x24), so
// the comparison is made on the image mean and on the mean of each image quadrant (48 pixels x
// 16384 spp); see docs/method.md "Volume ARIC" for the 32x24 study behind the bounds.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "cache/render_methods.h"
#include "core/geometry.h"
#include "core/scene_loader.h"
#include "../common/image_metrics.h"

namespace smokevis {
namespace {
using testing::meanLuminance;
// Measured (16x12, 2 spp, 64 sphere samples per record; pt 16384 spp): ~25 volume records, 47 % of
// the looked-up march points without a record (they count as 0); one cache's mean ratio is mostly
// record noise: 0.34-2.08 over cache seeds 0-11 (docs/method.md "near field", "Frozen
// transmittance"), so the brightness is judged on the mean over kSeeds caches (0.94 for seeds 0-7;
// 0.84 for 0-11). The pt itself: its image mean scatters by ~13 % at this budget (7 seeds at 32x24 x
// 4096 spp), and a pool of 44k spp at 32x24 puts ARIC's mean at 0.7-1.0x depending on the seed (the
// records miss part of the luminaires' glow: docs/method.md). The bounds leave that margin.
constexpr int kSeeds = 8;
constexpr double kMaxMiss = 0.6, kMeanTol = 0.45, kQuadrantTol = 0.75;

// Mean luminance of the w/2 x h/2 quadrant q (0 top-left, 1 top-right, 2 bottom-left, 3 bottom-right).
double quadrantMean(const Image& img, int q) {
  const int w = img.width / 2, h = img.height / 2, x0 = (q % 2) * w, y0 = (q / 2) * h;
  double s = 0;
  for (int y = y0; y < y0 + h; ++y)
    for (int x = x0; x < x0 + w; ++x) s += photometric(img.at(x, y));
  return s / double(w * h);
}

TEST(VolumeAricFds, CorridorAt60sFiniteCoveredAndAsBrightAsThePathTracer) {
  Scene sc = loadScene(std::string(SMOKEVIS_SOURCE_DIR) + "/scenes/fds-corridor/scene.json");
  RayTracer tracer(sc);
  Camera cam = sc.camera;
  cam.width = 16;
  cam.height = 12;
  RenderSettings ref_rs;
  ref_rs.spp = 16384;
  ref_rs.seed = 7;
  ref_rs.threads = 2;
  ref_rs.time = 60;
  const MethodResult ref = renderWithMethod("pt", sc, tracer, cam, ref_rs, CacheParams{});
  RenderSettings rs;
  rs.spp = 2;
  rs.threads = 2;
  rs.time = 60;
  CacheParams p;
  p.record_samples = 64;
  const MethodResult a = renderWithMethod("aric", sc, tracer, cam, rs, p);
  // Surface records in the dark soot used to come out NaN (a black record's fit weights overflowed).
  EXPECT_EQ(a.stats["nonfinite_rejected"].get<double>(), 0);
  for (const auto& px : a.image.pixels) ASSERT_TRUE(px.isFinite());
  EXPECT_GT(a.stats["volume_records"].get<double>(), 0);
  // Points the render looks up (camera-ray transmittance >= 1e-6) with no record: half of all
  // march points before (the placement resolved a 10 m segment in 15 cm steps).
  const double miss = a.stats["volume_render_misses"].get<double>() / a.stats["volume_render_points"].get<double>();
  const double ratio0 = meanLuminance(a.image) / meanLuminance(ref.image);
  double ratio = ratio0;  // the mean over kSeeds caches (seed 0 above, then 1 .. kSeeds - 1)
  for (int seed = 1; seed < kSeeds; ++seed) {
    RenderSettings r = rs;
    r.seed = uint64_t(seed);
    ratio += meanLuminance(renderWithMethod("aric", sc, tracer, cam, r, p).image) / meanLuminance(ref.image);
  }
  ratio /= kSeeds;
  double num = 0, den = 0;
  for (int q = 0; q < 4; ++q) {
    const double qa = quadrantMean(a.image, q), qr = quadrantMean(ref.image, q);
    num += (qa - qr) * (qa - qr);
    den += qr * qr;
  }
  const double qerr = std::sqrt(num / den);
  std::printf("aric: %d surface + %d volume records, %.1f s, misses %.3f; pt %.1f s; mean ratio %.3f (over %d cache "
              "seeds; seed 0: %.3f), quadrant relRMSE %.3f\n",
              a.stats["records"].get<int>(), a.stats["volume_records"].get<int>(), a.stats["wall_seconds"].get<double>(),
              miss, ref.stats["wall_seconds"].get<double>(), ratio, kSeeds, ratio0, qerr);
  EXPECT_LT(miss, kMaxMiss);
  EXPECT_NEAR(ratio, 1.0, kMeanTol);
  EXPECT_LT(qerr, kQuadrantTol);
}

}  // namespace
}  // namespace smokevis
