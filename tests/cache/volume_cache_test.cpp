// Volume ARIC cache: no NaN/Inf records, identical caches and images for 1 and 2 threads, empty or
// black media add no records, chi controls the records and the error against path tracing, and the
// spherical-zone baselines are reached from CacheParams::volume_zone.
#include "cache/volume_cache.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "cache/cache_common.h"
#include "cache/cache_state.h"
#include "cache/render_methods.h"
#include "core/geometry.h"
#include "core/integrator.h"
#include "volume_test_scenes.h"
#include "../common/image_metrics.h"

namespace smokevis {
namespace {
using testing::relRmseLuminance;

VolumeCacheParams fastParams() {
  VolumeCacheParams p;
  p.record_samples = 32;
  p.direct_samples = 4;
  p.fill_stride = 2;
  p.fill_steps = 32;
  return p;
}

// mediumRoomBlack's room (extinction 0.45, the given albedo) with a 2000 cd/m^2 quad
// [x0, x1] x [y0, y1] on the wall z = 0, facing the camera.
Scene roomWithLuminaire(int res, float albedo, float x0, float y0, float x1, float y1) {
  Scene sc = testing::mediumRoomBlack(res, 0.45f, albedo);
  testing::addAreaLightQuad(sc, {x0, y0, 0.001f}, {x1, y0, 0.001f}, {x1, y1, 0.001f}, {x0, y1, 0.001f}, 2000.0,
                            sc.materials.size() - 1);  // normal +z
  return sc;
}

// The reference: `pt`'s image (core/integrator.h, the volumetric path tracer with the pixel's
// low-discrepancy samples, what `smokevis render --method pt` runs) at spp samples per pixel
// (seed 99, 2 threads).
Image pathTracedReference(const Scene& sc, const RayTracer& tracer, int spp) {
  RenderSettings rs;
  rs.spp = spp;
  rs.seed = 99;
  rs.threads = 2;
  RenderStats rst;
  return renderPathTraced(sc, tracer, sc.camera, rs, &rst);
}

// A cache with parameters p filled from the scene's camera and rendered with rs (2 threads);
// *records: how many volume records it placed.
Image fillAndRender(const Scene& sc, const RayTracer& tracer, const VolumeCacheParams& p, const RenderSettings& rs,
                    VolumeCacheStats* st, size_t* records = nullptr) {
  VolumeCache cache(sc, tracer, p);
  tbb::task_arena arena(2);
  cache.fill(sc.camera, arena, st);
  Image img = cache.render(sc.camera, rs, arena, {}, st);
  if (records) *records = cache.records().size();
  return img;
}

TEST(VolumeCache, DeterministicForOneAndTwoThreadsAndFinite) {
  Scene sc = testing::mediumRoomBlack(16, 0.45f, 0.5f, 0.5f);
  RayTracer tracer(sc);
  Image img[2];
  std::vector<VolumeRecord> recs[2];
  for (int t = 0; t < 2; ++t) {
    VolumeCache cache(sc, tracer, fastParams());
    tbb::task_arena arena(t + 1);
    VolumeCacheStats st;
    cache.fill(sc.camera, arena, &st);
    RenderSettings rs;
    rs.spp = 2;
    img[t] = cache.render(sc.camera, rs, arena, {}, &st);
    recs[t] = cache.records();
    EXPECT_EQ(st.rejected_nonfinite, 0u);
    for (const auto& r : recs[t]) EXPECT_TRUE(r.isFinite());
    for (const auto& p : img[t].pixels) EXPECT_TRUE(p.isFinite());
  }
  ASSERT_GT(recs[0].size(), 0u);
  ASSERT_EQ(recs[0].size(), recs[1].size());
  for (size_t i = 0; i < recs[0].size(); ++i)
    EXPECT_EQ(std::memcmp(&recs[0][i], &recs[1][i], sizeof(VolumeRecord)), 0) << i;
  EXPECT_EQ(img[0].pixels, img[1].pixels);
}

TEST(VolumeCache, ValueOnlyRecordHasTheFullRecordsFluenceAndCostsFewerRays) {
  // What the spatio-temporal photometric checks compare: phi (and its error) bit for bit, without
  // the equivalent sources, axis fits and zone.
  const Scene sc = testing::mediumRoomBlack(8, 0.45f, 0.5f, 0.5f);
  const RayTracer tracer(sc);
  VolumeCacheParams p = fastParams();
  const VolumeCache cache(sc, tracer, p);
  const Vec3 xs[2] = {{2.0f, 1.0f, 2.0f}, {0.6f, 1.8f, 3.1f}};
  for (int i = 0; i < 2; ++i) {
    VolumeRecord full, value;
    uint64_t rf = 0, rv = 0;
    ASSERT_TRUE(cache.computeRecord(xs[i], 11 + i, &full, &rf));
    ASSERT_TRUE(cache.computeRecord(xs[i], 11 + i, &value, &rv, true));
    ASSERT_GT(photometric(full.phi), 0.0);
    EXPECT_EQ(std::memcmp(&full.phi, &value.phi, sizeof(Spectrum)), 0) << i;
    EXPECT_EQ(full.phi_stderr_rel, value.phi_stderr_rel) << i;
    EXPECT_TRUE(value.isFinite());
    EXPECT_LT(rv, rf) << i;  // no axis rays, no shadow rays of the fits
  }
}

// A black (absorbing-only) medium scatters nothing: no records, every segment skipped. An unlit one
// cannot be known to be dark before a record is computed: the fill stops after its first round.
TEST(VolumeCache, BlackMediumAddsNoRecordsAndUnlitMediumStopsAfterOneRound) {
  for (int which = 0; which < 2; ++which) {
    Scene sc = testing::mediumRoomBlack(12);
    if (which == 0) sc.media[0]->setAlbedo(Spectrum(0.0f));  // black: absorbs only
    if (which == 1) sc.lights.clear();                       // nothing lights it
    RayTracer tracer(sc);
    VolumeCache cache(sc, tracer, fastParams());
    tbb::task_arena arena(2);
    VolumeCacheStats st;
    cache.fill(sc.camera, arena, &st);
    if (which == 0) {
      EXPECT_EQ(st.records, 0u);
      EXPECT_EQ(st.segments_skipped, st.segments);
    } else {
      // unlit: records are placed only while the cache is empty (nothing known yet): one round
      EXPECT_LE(st.records, 4u);
    }
  }
}

// Lowering chi adds records and lowers the error against the path-traced reference (black walls:
// the image is the medium's in-scattering alone, so the error is the volume cache's).
TEST(VolumeCache, ChiControlsRecordsAndError) {
  Scene sc = testing::mediumRoomBlack(12);
  RayTracer tracer(sc);
  const Image ref = pathTracedReference(sc, tracer, 16384);  // noise ~1% relRMSE
  size_t prev_records = 0;
  double prev_err = 1e30;
  for (float chi : {0.5f, 0.15f, 0.03f}) {
    VolumeCacheParams p = fastParams();
    p.chi = chi;
    // 1024 sphere samples: at 256 the records' own noise (~3 % here) hides the difference between
    // chi 0.15 and 0.03 once the zones are short (docs/method.md "Axis lengths").
    p.record_samples = 1024;
    p.fill_stride = 1;
    VolumeCacheStats st;
    size_t records = 0;
    RenderSettings rs;
    rs.spp = 4;
    const Image img = fillAndRender(sc, tracer, p, rs, &st, &records);
    const double err = relRmseLuminance(img, ref);
    std::printf("chi %.2f: %zu records, relRMSE %.4f, misses %llu, relaxed %llu\n", chi, records, err,
                (unsigned long long)st.render_misses, (unsigned long long)st.render_relaxed);
    EXPECT_GT(records, prev_records) << chi;
    EXPECT_LT(err, prev_err) << chi;
    prev_records = records;
    prev_err = err;
  }
  EXPECT_LT(prev_err, 0.08);
}

// Edge samples in the volume render (docs/method.md "Edge samples"): a luminaire on the back wall of
// the black hazy room, seen through the haze. At 4 camera samples its outline pixels are most of the
// whole-image error against the path-traced reference; with edge samples (256 there) the error must
// fall to less than half, and pixels away from the luminaire must not change at all (same records,
// same samples).
TEST(VolumeCache, EdgeSamplesResolveALuminaireSeenThroughHaze) {
  const Scene sc = roomWithLuminaire(24, 0.5f, 0.6f, 1.0f, 1.4f, 1.6f);
  RayTracer tracer(sc);
  const Image ref = pathTracedReference(sc, tracer, 4096);
  VolumeCacheParams p = fastParams();
  p.record_samples = 256;
  VolumeCache cache(sc, tracer, p);
  tbb::task_arena arena(2);
  VolumeCacheStats st;
  cache.fill(sc.camera, arena, &st);
  RenderSettings rs;
  rs.spp = 4;
  rs.edge_spp = 0;
  VolumeCacheStats s0, s1;
  const Image plain = cache.render(sc.camera, rs, arena, {}, &s0);
  rs.edge_spp = 256;
  const Image edged = cache.render(sc.camera, rs, arena, {}, &s1);
  const double e0 = relRmseLuminance(plain, ref), e1 = relRmseLuminance(edged, ref);
  std::printf("whole image relRMSE %.4f -> %.4f, %llu edge pixels\n", e0, e1,
              (unsigned long long)s1.render_edge_pixels);
  EXPECT_EQ(s0.render_edge_pixels, 0u);
  EXPECT_GT(s1.render_edge_pixels, 0u);
  EXPECT_EQ(s1.render_edge_samples, s1.render_edge_pixels * (256u - 4u));
  EXPECT_LT(e1, 0.5 * e0);
  const std::vector<uint8_t> near = pixelsNearEmitters(tracer, sc.camera, 3);
  int far = 0;
  for (size_t i = 0; i < plain.pixels.size(); ++i)
    if (!near[i]) {
      ++far;
      for (int b = 0; b < kSpectrumBands; ++b) ASSERT_EQ(plain.pixels[i][b], edged.pixels[i][b]) << i;
    }
  EXPECT_GT(far, 400);  // most of the 576 pixels
}

// A luminaire's outline seen through an absorbing medium (albedo 0: no records, the pixel is the
// covered share of the quad times L_e T): the cache render's samples of a pixel are stratified over
// its area as pt's are (the pixel's low-discrepancy sequence), so 64 edge samples give the covered
// share to about 1/64 of L_e. Independent uniform positions would err by sqrt(p(1-p)/64), ~0.05.
TEST(VolumeCache, EdgePixelSamplesAreStratifiedOverThePixel) {
  const Scene sc = roomWithLuminaire(48, 0.0f, 0.63f, 1.07f, 1.41f, 1.61f);
  RayTracer tracer(sc);
  const Image ref = pathTracedReference(sc, tracer, 4096);
  RenderSettings rs;
  rs.spp = 4;
  rs.edge_spp = 64;
  VolumeCacheStats st;
  size_t records = 1;
  const Image img = fillAndRender(sc, tracer, fastParams(), rs, &st, &records);
  EXPECT_EQ(records, 0u);
  ASSERT_GT(st.render_edge_pixels, 0u);
  const std::vector<float> y = luminanceOf(img), yr = luminanceOf(ref);
  const float full = *std::max_element(yr.begin(), yr.end());
  double se = 0;
  int n = 0;
  for (size_t i = 0; i < y.size(); ++i)
    if (yr[i] > 0.05f * full && yr[i] < 0.95f * full) {  // pixels the outline crosses
      se += double(y[i] - yr[i]) * double(y[i] - yr[i]);
      ++n;
    }
  ASSERT_GT(n, 20);
  const double rms = std::sqrt(se / n) / full;
  std::printf("%d outline pixels, RMS error %.4f of L_e T\n", n, rms);
  EXPECT_LT(rms, 0.025);
}

// The render's step in homogeneous media (docs/method.md "Rendering"): extent / 50 instead of the
// grids' extent / 200 changes the image far less than the records' own error against pt does, with
// a quarter of the lookups.
TEST(VolumeCache, HomogeneousMediaRenderWithACoarserStep) {
  const Scene sc = testing::mediumRoomBlack(16);
  RayTracer tracer(sc);
  const Image ref = pathTracedReference(sc, tracer, 4096);
  Image img[2];
  uint64_t points[2];
  RenderSettings rs;
  rs.spp = 4;
  for (int k = 0; k < 2; ++k) {
    VolumeCacheParams p = fastParams();
    if (k == 1) p.render_step = 4.0f / 200.0f;  // the room is 4 m: the grids' step
    VolumeCacheStats st;
    img[k] = fillAndRender(sc, tracer, p, rs, &st);
    points[k] = st.render_points;
  }
  const double change = relRmseLuminance(img[0], img[1]), err = relRmseLuminance(img[1], ref);
  std::printf("lookups %llu -> %llu, image change %.4f, error against pt %.4f\n", (unsigned long long)points[1],
              (unsigned long long)points[0], change, err);
  EXPECT_LT(points[0] * 3, points[1]);
  EXPECT_LT(change, 0.25 * err);
}

// `--method aric` with CacheParams::volume_zone (what `--volume-zone` and a study's
// accuracy.volume_zone set): the kind reaches the volume cache and STATS, its records have the
// kind's zones, the spheres place records of their own (min <= harmonic mean of the same
// distances: smaller zones, more records to cover the rays to chi) and give a finite image near the
// adaptive one; a render with another kind on the same state does not reuse the records.
TEST(VolumeCache, ZoneKindReachesTheCacheThroughCacheParams) {
  Scene sc = testing::mediumRoomBlack(10);
  RayTracer tracer(sc);
  RenderSettings rs;
  rs.spp = 2;
  rs.seed = 3;
  rs.threads = 2;
  CacheParams p;
  p.record_samples = 32;
  p.chi = 0.15;
  size_t records[3] = {};
  double mean[3] = {};
  for (VolumeZone z : kVolumeZones) {
    const int k = int(z);
    p.volume_zone = z;
    auto state = makeCacheState();
    const MethodResult r = renderWithMethod("aric", sc, tracer, sc.camera, rs, p, state.get());
    EXPECT_EQ(r.stats["volume_zone"], volumeZoneName(z));
    ASSERT_TRUE(state->volume);
    EXPECT_EQ(state->volume->params().zone, z);
    records[k] = state->volume->records().size();
    EXPECT_EQ(r.stats["volume_records"].get<size_t>(), records[k]);
    ASSERT_GT(records[k], 0u) << volumeZoneName(z);
    for (const VolumeRecord& R : state->volume->records()) {
      ASSERT_EQ(R.spherical, z != VolumeZone::Adaptive) << volumeZoneName(z);
      if (R.spherical) {
        for (float l : R.len) ASSERT_EQ(l, R.len[0]) << "a spherical record has one radius";
      }
    }
    for (const auto& px : r.image.pixels) ASSERT_TRUE(px.isFinite()) << volumeZoneName(z);
    mean[k] = testing::meanLuminance(r.image);
    std::printf("%s: %zu volume records, mean %.4g cd/m2\n", volumeZoneName(z), records[k], mean[k]);
    if (z == VolumeZone::SphereMin) {
      // Same state, adaptive zones: the sphere-min records are not reused.
      CacheParams q = p;
      q.volume_zone = VolumeZone::Adaptive;
      const MethodResult ra = renderWithMethod("aric", sc, tracer, sc.camera, rs, q, state.get());
      EXPECT_EQ(ra.stats["volume_zone"], "adaptive");
      EXPECT_EQ(ra.stats["volume_records_created"].get<size_t>(), state->volume->records().size());
      for (const VolumeRecord& R : state->volume->records()) ASSERT_FALSE(R.spherical);
    }
  }
  const int A = int(VolumeZone::Adaptive), M = int(VolumeZone::SphereMin), H = int(VolumeZone::SphereHarmonic);
  EXPECT_NE(records[M], records[A]);
  EXPECT_GE(records[M], records[H]);
  for (int k : {M, H}) EXPECT_NEAR(mean[k] / mean[A], 1.0, 0.25) << k;
}

}  // namespace
}  // namespace smokevis
