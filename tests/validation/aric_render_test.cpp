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

// The 32 x 32 test box, its converged pt image (1024 spp, seed 5) and the pixels near its emitter
// (pixelsNearEmitters), made once for the tests that measure against it.
struct ConvergedBox {
  Scene s = smallCornellLikeBox(32, 32);
  RayTracer tracer{s};
  Image ref;
  std::vector<uint8_t> near;
  ConvergedBox() {
    RenderSettings rs;
    rs.spp = 1024;
    rs.seed = 5;
    rs.threads = 2;
    ref = renderWithMethod("pt", s, tracer, s.camera, rs, CacheParams{}).image;
    near = pixelsNearEmitters(tracer, s.camera);
  }
};
const ConvergedBox& convergedBox() {
  static const ConvergedBox box;
  return box;
}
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
      // Rendering from the records casts one camera ray per sample (edge samples included) and
      // nothing else.
      EXPECT_EQ(a.stats["render_rays"].get<uint64_t>(),
                uint64_t(24 * 24 * 2) + a.stats["render_edge_samples"].get<uint64_t>());
      EXPECT_GT(a.stats["render_edge_pixels"].get<uint64_t>(), 0u);  // the box's luminaire is in view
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

// Edge samples (docs/method.md "Edge samples"): at 4 camera samples per pixel, the pixels the
// luminaire's outline crosses are most of a cache render's whole-image error against the converged
// path tracer (a bright panel, partly covered); the automatic edge samples (64 there) must take
// most of it out, for ARIC and for a Ward cache alike, and leave the error away from the emitter as
// it was (the pixels it excludes are the ones that change). The fill covers the edge samples too
// (cache/cache_common.h renderSampleBatches): no shaded point without a record. (HMDIC: 0.117 ->
// 0.008 here too, but its neighbour clamping leaves a few points uncovered, as without edges.)
TEST(AricRender, EdgeSamplesTakeTheLuminairesOutlineOutOfTheWholeImageError) {
  const auto& [s, tracer, ref, near] = convergedBox();
  RenderSettings rs;
  rs.threads = 2;
  rs.spp = 4;
  rs.seed = 1;
  for (const std::string m : {"aric", "mdic"}) {
    CacheParams p;
    p.record_samples = 256;
    rs.edge_spp = 0;
    const MethodResult plain = renderWithMethod(m, s, tracer, s.camera, rs, p);
    rs.edge_spp = -1;
    const MethodResult edged = renderWithMethod(m, s, tracer, s.camera, rs, p);
    const double w0 = relRmseLuminance(plain.image, ref), w1 = relRmseLuminance(edged.image, ref);
    const double a0 = luminanceRelRMSE(plain.image, ref, near), a1 = luminanceRelRMSE(edged.image, ref, near);
    std::printf("%s: whole image %.4f -> %.4f, away from the emitter %.4f -> %.4f, %d edge pixels\n", m.c_str(), w0,
                w1, a0, a1, edged.stats["render_edge_pixels"].get<int>());
    EXPECT_EQ(plain.stats["render_edge_pixels"].get<int>(), 0) << m;
    EXPECT_GT(edged.stats["render_edge_pixels"].get<int>(), 0) << m;
    EXPECT_LT(w1, 0.5 * w0) << m;
    EXPECT_LT(a1, 1.1 * a0) << m;
    EXPECT_EQ(edged.stats["render_misses"].get<int>(), 0) << m << ": an edge sample without a record";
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
  // near: pixels at least 2 pixels away from any pixel whose centre sees the emitter.
  const auto& [s, tracer, ref, near] = convergedBox();
  RenderSettings rs;
  rs.threads = 2;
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
