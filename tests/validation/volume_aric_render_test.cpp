// `--method aric` on a scene with media, through renderWithMethod (the CLI's and the study runner's
// entry point): surface ARIC records + volume ARIC records against the converged volumetric path
// tracer (`pt`, core/volpath), and bit-identical results for 1 and 2 threads.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "../cache/volume_test_scenes.h"
#include "cache/render_methods.h"
#include "core/geometry.h"
#include "../common/image_metrics.h"

namespace smokevis {
namespace {
using testing::meanLuminance;
using testing::relRmseLuminance;
constexpr int kRefSpp = 2048;
// Measured (16x16, 4 spp vs 2048 spp, pt noise included): mean -0.3%, relRMSE 6.5% with the surface
// records at half rho in smoke (+0.2%, 6.7% before; +3.4%, 7.8% before the volume records' near
// field, docs/method.md).
constexpr double kMeanTol = 0.05, kRmseTol = 0.10;



// Grey room (rho = 0.5) with a lamp in clear air above a homogeneous haze (sigma_t = 0.45 /m,
// albedo 0.5): the image mixes in-scattered light (volume records) and lit walls seen through the
// haze (surface records, whose paths see the haze).
Scene smokeRoom(int res) { return testing::mediumRoomBlack(res, 0.45f, 0.5f, 0.5f); }

TEST(VolumeAricRender, AricWithMediaMatchesConvergedPathTracer) {
  Scene sc = smokeRoom(16);
  RayTracer tracer(sc);
  RenderSettings ref_rs;
  ref_rs.spp = kRefSpp;
  ref_rs.seed = 7;
  ref_rs.threads = 2;
  const MethodResult ref = renderWithMethod("pt", sc, tracer, sc.camera, ref_rs, CacheParams{});
  RenderSettings rs;
  rs.spp = 4;
  rs.threads = 2;
  CacheParams p;
  p.chi = 0.02;
  p.rho = 0.02;  // the surface records' accuracy (docs/method.md: 0.1 reads ~4% low in a grey box)
  p.record_samples = 256;
  const MethodResult a = renderWithMethod("aric", sc, tracer, sc.camera, rs, p);
  ASSERT_TRUE(a.stats.contains("volume_records"));
  EXPECT_GT(a.stats["volume_records"].get<double>(), 0);
  EXPECT_GT(a.stats["records"].get<double>(), 0);
  EXPECT_EQ(a.stats["nonfinite_rejected"].get<double>(), 0);
  for (const auto& px : a.image.pixels) ASSERT_TRUE(px.isFinite());
  const double ratio = meanLuminance(a.image) / meanLuminance(ref.image);
  const double err = relRmseLuminance(a.image, ref.image);
  std::printf("aric: %d surface + %d volume records, %.2f s; pt %d spp %.2f s; mean ratio %.4f, relRMSE %.4f\n",
              a.stats["records"].get<int>(), a.stats["volume_records"].get<int>(),
              a.stats["wall_seconds"].get<double>(), ref_rs.spp, ref.stats["wall_seconds"].get<double>(), ratio, err);
  EXPECT_NEAR(ratio, 1.0, kMeanTol);
  EXPECT_LT(err, kRmseTol);
}

TEST(VolumeAricRender, IdenticalForOneAndTwoThreads) {
  Scene sc = smokeRoom(10);
  RayTracer tracer(sc);
  CacheParams p;
  p.record_samples = 32;
  Image img[2];
  nlohmann::json st[2];
  for (int t = 0; t < 2; ++t) {
    RenderSettings rs;
    rs.spp = 2;
    rs.threads = t + 1;
    const MethodResult r = renderWithMethod("aric", sc, tracer, sc.camera, rs, p);
    img[t] = r.image;
    st[t] = r.stats;
  }
  EXPECT_GT(st[0]["volume_records"].get<int>(), 0);
  EXPECT_EQ(st[0]["records"], st[1]["records"]);
  EXPECT_EQ(st[0]["volume_records"], st[1]["volume_records"]);
  EXPECT_EQ(img[0].pixels, img[1].pixels);
}

// A second render of the same view with the same CacheState reuses every record.
TEST(VolumeAricRender, SecondRenderReusesRecords) {
  Scene sc = smokeRoom(10);
  RayTracer tracer(sc);
  CacheParams p;
  p.record_samples = 32;
  RenderSettings rs;
  rs.spp = 1;
  auto state = makeCacheState();
  const MethodResult a = renderWithMethod("aric", sc, tracer, sc.camera, rs, p, state.get());
  const MethodResult b = renderWithMethod("aric", sc, tracer, sc.camera, rs, p, state.get());
  EXPECT_EQ(a.stats["volume_records"], b.stats["volume_records"]);
  EXPECT_EQ(b.stats["volume_records_created"].get<int>(), 0);
  EXPECT_EQ(b.stats["records_created"].get<int>(), 0);
}

}  // namespace
}  // namespace smokevis
