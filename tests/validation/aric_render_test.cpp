// ARIC / MDIC / HMDIC rendering through renderWithMethod: deterministic for 1 and 2 threads, no
// NaN/Inf, no shadow ray at render for ARIC, and close to the converged path tracer.
#include <gtest/gtest.h>

#include <cmath>

#include "cache/aric_cache.h"
#include "cache/cache_common.h"
#include "cache/cache_state.h"
#include "cache/render_methods.h"
#include "core/geometry.h"
#include "tests/common/test_scenes.h"
#include "../common/image_metrics.h"

using namespace smokevis;
using namespace smokevis::testing;

namespace {
using smokevis::testing::relRmseLuminance;
}  // namespace

TEST(AricRender, IdenticalRecordsAndImagesForOneAndTwoThreadsNoNaN) {
  const Scene s = smallCornellLikeBox(24, 24);
  RayTracer tracer(s);
  CacheParams p;
  p.record_samples = 48;
  for (const std::string m : {"aric", "mdic", "hmdic"}) {
    RenderSettings r1, r2;
    r1.threads = 1;
    r2.threads = 2;
    r1.spp = r2.spp = 2;
    auto st1 = makeCacheState(), st2 = makeCacheState();
    const MethodResult a = renderWithMethod(m, s, tracer, s.camera, r1, p, st1.get());
    const MethodResult b = renderWithMethod(m, s, tracer, s.camera, r2, p, st2.get());
    EXPECT_EQ(a.stats["records"], b.stats["records"]) << m;
    EXPECT_GT(a.stats["records"].get<int>(), 0) << m;
    ASSERT_EQ(a.image.pixels.size(), b.image.pixels.size());
    for (size_t i = 0; i < a.image.pixels.size(); ++i) {
      ASSERT_TRUE(a.image.pixels[i] == b.image.pixels[i]) << m << " pixel " << i;
      ASSERT_TRUE(a.image.pixels[i].isFinite()) << m << " pixel " << i;
    }
    EXPECT_EQ(a.stats["nonfinite_rejected"].get<int>(), 0) << m;
    if (m == "aric") {
      for (const AricRecord& R : st1->aric->records()) EXPECT_TRUE(R.isFinite());
      const auto& ra = st1->aric->records();
      const auto& rb = st2->aric->records();
      ASSERT_EQ(ra.size(), rb.size());
      for (size_t i = 0; i < ra.size(); ++i) {
        EXPECT_TRUE(ra[i].p == rb[i].p && ra[i].E == rb[i].E && ra[i].G2[3] == rb[i].G2[3]) << i;
        for (int k = 0; k < kAricAxes; ++k) EXPECT_EQ(ra[i].len[k], rb[i].len[k]);
      }
      // Rendering from the records casts one camera ray per sample and nothing else.
      EXPECT_EQ(a.stats["render_rays"].get<uint64_t>(), uint64_t(24 * 24 * 2));
    }
    // A second render reuses the records (same view: nothing new). Not for HMDIC: its neighbour
    // clamping shrinks radii after the fact, so a second pass finds a few uncovered points.
    if (m != "hmdic") {
      const MethodResult again = renderWithMethod(m, s, tracer, s.camera, r1, p, st1.get());
      EXPECT_EQ(again.stats["records_created"].get<int>(), 0) << m;
    }
  }
}

TEST(AricRender, CloseToTheConvergedPathTracerAndBetterWithSmallerRho) {
  const Scene s = smallCornellLikeBox(32, 32);
  RayTracer tracer(s);
  RenderSettings rs;
  rs.spp = 512;
  const MethodResult ref = renderWithMethod("pt", s, tracer, s.camera, rs, CacheParams{});
  const std::vector<uint8_t> near = pixelsNearEmitters(tracer, s.camera);
  rs.spp = 4;  // antialiased like the reference (hard edges at pixel centres would count as error)
  double prev = 1e30;
  for (double rho : {0.4, 0.05}) {
    CacheParams p;
    p.record_samples = 256;
    p.rho = rho;
    const MethodResult a = renderWithMethod("aric", s, tracer, s.camera, rs, p);
    // Away from the emitter: at 4 spp its edge pixels' antialiasing noise is most of the
    // whole-image error (0.115 at both rho) and hides the cache's.
    const double e = luminanceRelRMSE(a.image, ref.image, near);
    std::printf("rho %.2f: records %d relRMSE away from the emitter %.4f (whole image %.4f)\n", rho,
                a.stats["records"].get<int>(), e, relRmseLuminance(a.image, ref.image));
    EXPECT_LT(e, prev) << "smaller rho must lower the error";
    EXPECT_LT(e, 0.15) << "ARIC luminance relRMSE vs pt at rho " << rho;
    prev = e;
  }
}

// Regression for the Cornell-box plateau (docs/method.md "Filling at the render's samples"): the
// caches were filled at pixel centres only, so jittered render samples between them found no
// record (ARIC 2%, MDIC 19% of the samples) and fell back to relaxed zones or to zero: images 3-7%
// too dark whatever the quality. Physics checked against a converged path tracer, away from the
// emitter (whose edge pixels measure camera-ray antialiasing, not the cache):
//  * every shaded point is covered (no miss),
//  * the mean luminance bias is within 4 % at loose rho and 2.5 % at the tight one (MDIC: 3 %), and
//  * the error falls as the quality setting is tightened.
// ARIC's bias was -9.2 % at rho = 0.3 and -2.9 % at rho = 0.03 here (now about -2.3 % and -1.8 %):
// its equivalent-source re-estimate, which the fits and the rho test trust, drifted low away from
// the record — grazing hits held isotropic, the visibility of indirect sources re-tested one-sidedly
// and axes reaching the surrounding surfaces (docs/method.md "Equivalent sources", "Visibility of
// indirect sources", "Axis lengths").
TEST(AricRender, NoBiasAgainstConvergedPathTracerAndErrorFallsWithQuality) {
  const int W = 32, H = 32;
  const Scene s = smallCornellLikeBox(W, H);
  RayTracer tracer(s);
  RenderSettings rs;
  rs.spp = 1024;
  rs.seed = 5;
  rs.threads = 2;
  const Image ref = renderWithMethod("pt", s, tracer, s.camera, rs, CacheParams{}).image;
  // Pixels at least 2 pixels away from any pixel whose centre sees the emitter.
  const std::vector<uint8_t> near = pixelsNearEmitters(tracer, s.camera);
  auto measure = [&](const Image& a, double* bias, double* rmse) {
    *bias = luminanceBias(a, ref, near);
    *rmse = luminanceRelRMSE(a, ref, near);
  };
  rs.spp = 8;
  rs.seed = 1;
  struct Setting {
    const char* method;
    double rho, a, max_bias;
  };
  const std::vector<std::vector<Setting>> ladders = {{{"aric", 0.3, 0.2, 0.04}, {"aric", 0.03, 0.2, 0.025}},
                                                     {{"mdic", 0.1, 0.6, 0.03}, {"mdic", 0.1, 0.15, 0.03}}};
  for (const auto& ladder : ladders) {
    double prev = 1e30;
    for (const Setting& st : ladder) {
      CacheParams p;
      p.record_samples = 256;
      p.rho = st.rho;
      p.a = st.a;
      const MethodResult r = renderWithMethod(st.method, s, tracer, s.camera, rs, p);
      double bias, rmse;
      measure(r.image, &bias, &rmse);
      std::printf("%s rho %.2f a %.2f: records %d misses %d bias %+.4f relRMSE %.4f\n", st.method, st.rho, st.a,
                  r.stats["records"].get<int>(), r.stats["render_misses"].get<int>(), bias, rmse);
      EXPECT_EQ(r.stats["render_misses"].get<int>(), 0) << st.method << ": a shaded point without a record";
      EXPECT_LT(std::fabs(bias), st.max_bias) << st.method << " rho " << st.rho << " a " << st.a;
      EXPECT_LT(rmse, prev) << st.method << ": tighter quality must lower the error";
      prev = rmse;
    }
  }
}
