// The spatio-temporal ARIC cache of studies (cache/spatiotemporal_aric.h, issue 8) on a grey room
// whose smoke thickens over four keyframes: frames against the converged path tracer, records
// reused across instants, the same numbers for 1 and 2 threads, lifetimes cut behind a turning
// observer, and a keyframe appended to a built cache (the daemon's case) against building with
// every keyframe at once.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "cache/cache_state.h"
#include "cache/render_methods.h"
#include "core/geometry.h"
#include "volume_test_scenes.h"
#include "../common/image_metrics.h"

namespace smokevis {
namespace {
using testing::meanLuminance;
using testing::relRmseLuminance;

const std::vector<float> kTimes = {0, 10, 20, 30};
const std::vector<float> kSigma = {0.15f, 0.3f, 0.45f, 0.6f};



RenderSettings settings(int threads = 2) {
  RenderSettings rs;
  rs.spp = 2;
  rs.seed = 3;
  rs.threads = threads;
  return rs;
}

CacheParams params() {
  CacheParams p;
  p.record_samples = 64;
  p.chi = 0.05;
  return p;
}

std::vector<StudyInstant> staticInstants(const Scene& sc, const std::vector<double>& times) {
  std::vector<StudyInstant> v;
  for (double t : times) v.push_back({t, sc.camera});
  return v;
}

struct StudyRun {
  std::vector<nlohmann::json> build;
  std::vector<MethodResult> frames;
};

StudyRun runStudy(const Scene& sc, const RayTracer& tracer, const std::vector<StudyInstant>& in, CacheState* state,
             const CacheParams& p = params(), int threads = 2) {
  StudyRun r;
  nlohmann::json summary;
  r.build = buildSpatioTemporal(sc, tracer, in, settings(threads), p, state, {}, &summary);
  for (const auto& i : in) {
    RenderSettings rs = settings(threads);
    rs.time = float(i.time);
    r.frames.push_back(renderSpatioTemporal(sc, tracer, i, rs, p, state));
  }
  return r;
}

TEST(SpatioTemporalAric, UsedForAricOnKeyframedSmokeOnly) {
  const Scene smoke = testing::smokeRoomKeyframed(8, kTimes, kSigma);
  const Scene one = testing::smokeRoomKeyframed(8, {0}, {0.3f});
  const Scene haze = testing::mediumRoomBlack(8);
  EXPECT_TRUE(usesSpatioTemporalCache("aric", smoke));
  EXPECT_FALSE(usesSpatioTemporalCache("pt", smoke));
  EXPECT_FALSE(usesSpatioTemporalCache("aric", one)) << "one keyframe: static smoke, the plain caches";
  EXPECT_FALSE(usesSpatioTemporalCache("aric", haze));
}

// An intermediate instant (smoke blended between keyframes 1 and 2) against the converged volumetric
// path tracer: the tolerances of the plain volume ARIC's test (tests/validation/volume_aric_render_test).
TEST(SpatioTemporalAric, IntermediateInstantMatchesConvergedPathTracer) {
  const Scene sc = testing::smokeRoomKeyframed(12, kTimes, kSigma);
  const RayTracer tracer(sc);
  auto state = makeCacheState();
  CacheParams p = params();
  p.record_samples = 128;
  p.rho = 0.05;
  p.chi = 0.03;
  const StudyRun r = runStudy(sc, tracer, staticInstants(sc, {0, 7.5, 15, 22.5}), state.get(), p);
  RenderSettings ref_rs;
  ref_rs.spp = 1024;
  ref_rs.seed = 11;
  ref_rs.threads = 2;
  ref_rs.time = 15;
  const MethodResult ref = renderWithMethod("pt", sc, tracer, sc.camera, ref_rs, CacheParams{});
  const Image& a = r.frames[2].image;
  for (const auto& px : a.pixels) ASSERT_TRUE(px.isFinite());
  const double ratio = meanLuminance(a) / meanLuminance(ref.image);
  const double err = relRmseLuminance(a, ref.image);
  std::printf("spatio-temporal aric at t=15: %d surface + %d volume records alive; mean ratio %.4f, relRMSE %.4f\n",
              r.frames[2].stats["records"].get<int>(), r.frames[2].stats["volume_records"].get<int>(), ratio, err);
  EXPECT_NEAR(ratio, 1.0, 0.06);
  EXPECT_LT(err, 0.12);
  EXPECT_EQ(r.frames[2].stats["render_misses"].get<int>(), 0);
}

// A static observer over one keyframe step: the first instant creates the records, the following
// ones (same segment, smoke changing) find them fully valid and create (almost) none.
TEST(SpatioTemporalAric, InstantsOfOneSegmentReuseTheFirstInstantsRecords) {
  const Scene sc = testing::smokeRoomKeyframed(10, kTimes, kSigma);
  const RayTracer tracer(sc);
  auto state = makeCacheState();
  const StudyRun r = runStudy(sc, tracer, staticInstants(sc, {0, 2.5, 5, 7.5}), state.get());
  const int first = r.build[0]["records_created"].get<int>();
  ASSERT_GT(first, 0);
  EXPECT_EQ(r.build[0]["records_reused"].get<int>(), 0);
  int later = 0;
  for (size_t i = 1; i < r.build.size(); ++i) {
    later += r.build[i]["records_created"].get<int>();
    EXPECT_GE(r.build[i]["records_reused"].get<int>(), first * 9 / 10) << "instant " << i;
  }
  std::printf("created: %d at t=0, %d over the 3 later instants\n", first, later);
  EXPECT_LT(later, first / 5) << "later instants of the same segment rebuilt the cache";
}

TEST(SpatioTemporalAric, IdenticalForOneAndTwoThreads) {
  const Scene sc = testing::smokeRoomKeyframed(8, kTimes, kSigma);
  const RayTracer tracer(sc);
  std::vector<Image> img;
  std::vector<int> records;
  for (int threads : {1, 2}) {
    auto state = makeCacheState();
    const StudyRun r = runStudy(sc, tracer, staticInstants(sc, {0, 12, 25}), state.get(), params(), threads);
    img.push_back(r.frames[1].image);
    records.push_back(r.frames[2].stats["records_total"].get<int>());
  }
  EXPECT_GT(records[0], 0);
  EXPECT_EQ(records[0], records[1]);
  EXPECT_EQ(img[0].pixels, img[1].pixels);
}

// The observer of the visibility tests: in the smoke room at z = 3.5, looking at the z = 0 wall.
Camera lookingAhead(const Scene& sc) {
  Camera c = sc.camera;
  c.position = {2.0f, 1.5f, 3.5f};
  c.look_at = {2.0f, 1.3f, 0.0f};
  return c;
}

// The observer looks at the far (z = 0) wall at t = 0 and turns to the opposite wall from t = 10 on:
// the records created at t = 0 are not visible to the camera at later keyframes, so the visibility
// test cuts their lifetime to one keyframe step (two steps cut from the three the axis allows);
// with an observer who keeps looking, visibility cuts nothing (photometry may still cut).
TEST(SpatioTemporalAric, VisibilityShortensLifetimesBehindATurningObserver) {
  const Scene sc = testing::smokeRoomKeyframed(8, kTimes, kSigma);
  const RayTracer tracer(sc);
  const Camera ahead = lookingAhead(sc);
  Camera behind = ahead;
  behind.position = {2.0f, 1.5f, 0.5f};
  behind.look_at = {2.0f, 1.3f, 4.0f};
  struct Counts {
    int records = 0, one_step = 0, cut_visibility = 0;
  };
  auto count = [&](const std::vector<StudyInstant>& in) {
    auto state = makeCacheState();
    nlohmann::json summary;
    const auto b = buildSpatioTemporal(sc, tracer, in, settings(), params(), state.get(), {}, &summary);
    const SpatioTemporalAric& c = *state->temporal;
    Counts k;
    k.records = b[0]["surface_records_created"].get<int>();  // the records of t = 0 come first
    for (int i = 0; i < k.records; ++i)
      if (c.surfaceRecord(size_t(i)).n_e == c.surfaceRecord(size_t(i)).n_s + 1) ++k.one_step;
    k.cut_visibility = b[0]["lifetime_steps_cut_visibility"].get<int>();
    return k;
  };
  const Counts turn = count({{0, ahead}, {10, behind}, {20, behind}, {30, behind}});
  const Counts still = count({{0, ahead}, {10, ahead}, {20, ahead}, {30, ahead}});
  std::printf("t=0 surface records: turning %d (%d one step, %d steps cut by visibility incl. volume), "
              "still %d (%d one step, %d cut)\n",
              turn.records, turn.one_step, turn.cut_visibility, still.records, still.one_step, still.cut_visibility);
  ASSERT_GT(turn.records, 0);
  EXPECT_GE(turn.one_step, turn.records * 9 / 10);
  EXPECT_GE(turn.cut_visibility, 2 * turn.records * 9 / 10);
  EXPECT_LT(still.cut_visibility, still.records / 10);
}

TEST(SpatioTemporalAric, ARecordSeenDuringTheStepLivesThroughIt) {
  // The observer looks ahead at t = 0, 10 and 15 and turns round on the spot at 20 (a keyframe)
  // and 30, so that everything made at t = 0 is behind it: the records of t = 0 are seen during
  // the step (10, 20] though not at T_e = 20 itself, so they keep that step (the step's instants
  // are the observer at T_e); none keeps the step (20, 30]. Their creation does not depend on the
  // later views, so each record's lifetime is exactly min(its lifetime for an observer that never
  // turns, 2 steps).
  const Scene sc = testing::smokeRoomKeyframed(8, kTimes, kSigma);
  const RayTracer tracer(sc);
  const Camera ahead = lookingAhead(sc);
  Camera behind = ahead;
  behind.look_at = {2.0f, 1.3f, 8.0f};
  auto lifetimes = [&](const std::vector<StudyInstant>& in) {
    auto state = makeCacheState();
    nlohmann::json summary;
    const auto b = buildSpatioTemporal(sc, tracer, in, settings(), params(), state.get(), {}, &summary);
    const SpatioTemporalAric& c = *state->temporal;
    std::vector<int> n_e;  // the records of t = 0 come first
    for (int i = 0; i < b[0]["surface_records_created"].get<int>(); ++i) n_e.push_back(c.surfaceRecord(size_t(i)).n_e);
    for (int i = 0; i < b[0]["volume_records_created"].get<int>(); ++i) n_e.push_back(c.volumeRecord(size_t(i)).n_e);
    return n_e;
  };
  const std::vector<int> turn = lifetimes({{0, ahead}, {10, ahead}, {15, ahead}, {20, behind}, {30, behind}});
  const std::vector<int> still = lifetimes({{0, ahead}, {10, ahead}, {15, ahead}, {20, ahead}, {30, ahead}});
  ASSERT_EQ(turn.size(), still.size());
  ASSERT_GT(turn.size(), 0u);
  int two_steps = 0;
  for (size_t i = 0; i < turn.size(); ++i) {
    EXPECT_EQ(turn[i], std::min(still[i], 2)) << i;
    two_steps += turn[i] == 2;
  }
  // Not vacuous: photometry lets many live two steps here, which the nearest-instant rule (the
  // observer at T_e = 20 looks away) would cut to one.
  EXPECT_GE(two_steps, int(turn.size()) / 4);
}

// Carried primary records (docs/method.md): where the lighting at a record does not change over its
// life, its R_mid and R_end are R_start carried (a value-only evaluation each), not evaluated in full.
// Smoke alike at every keyframe: one full evaluation per record, and the frames are those of the
// static instant. Smoke thickening 0.15 -> 0.6 m^-1: the nodes whose lighting moves are evaluated.
TEST(SpatioTemporalAric, RecordsWhoseLightingHoldsCostOneFullEvaluation) {
  auto totals = [](const StudyRun& r, const char* key) {
    long n = 0;
    for (const auto& b : r.build) n += b[key].get<long>();
    return n;
  };
  const Scene still = testing::smokeRoomKeyframed(8, kTimes, {0.3f, 0.3f, 0.3f, 0.3f});
  const RayTracer still_tracer(still);
  auto state = makeCacheState();
  const StudyRun a = runStudy(still, still_tracer, staticInstants(still, {0, 5, 15, 25}), state.get());
  const long created = totals(a, "records_created");
  ASSERT_GT(created, 0);
  EXPECT_EQ(totals(a, "evaluations"), created);
  EXPECT_GE(totals(a, "carried_primaries"), 2 * created);
  EXPECT_LT(relRmseLuminance(a.frames[2].image, a.frames[0].image), 1e-4) << "the smoke and the records do not change";

  const Scene thick = testing::smokeRoomKeyframed(8, kTimes, kSigma);
  const RayTracer thick_tracer(thick);
  auto state2 = makeCacheState();
  const StudyRun b = runStudy(thick, thick_tracer, staticInstants(thick, {0, 5, 15, 25}), state2.get());
  const long created2 = totals(b, "records_created");
  std::printf("thickening smoke: %ld records, %ld full evaluations, %ld carried primaries\n", created2,
              totals(b, "evaluations"), totals(b, "carried_primaries"));
  EXPECT_GT(totals(b, "evaluations"), 2 * created2);
}

// The daemon's case: a cache built over keyframes 0-20, then keyframe 30 appended to the scene's
// smoke. The open records are extended, the new instant creates far fewer records than a fresh
// build, and its frame at t = 25 is as accurate (against the converged path tracer) as the one of
// a cache built with all four keyframes at once.
TEST(SpatioTemporalAric, AppendedKeyframeMatchesBuildingWithAllKeyframes) {
  CacheParams p = params();
  p.record_samples = 128;
  p.rho = 0.05;
  p.chi = 0.03;
  Scene inc = testing::smokeRoomKeyframed(12, {0, 10, 20}, {kSigma[0], kSigma[1], kSigma[2]});
  const RayTracer tracer_inc(inc);
  auto state = makeCacheState();
  const StudyRun first = runStudy(inc, tracer_inc, staticInstants(inc, {0, 10, 20}), state.get(), p);
  inc.media[0]->addKeyframe(testing::uniformSmokeKeyframe(kSigma[3], kTimes[3]));
  nlohmann::json summary;
  const auto b = buildSpatioTemporal(inc, tracer_inc, staticInstants(inc, {25}), settings(), p, state.get(), {},
                                     &summary);
  EXPECT_FALSE(summary["fresh_cache"].get<bool>());
  EXPECT_GT(summary["records_extended"].get<int>(), 0);
  RenderSettings rs = settings();
  rs.time = 25;
  const MethodResult a = renderSpatioTemporal(inc, tracer_inc, {25, inc.camera}, rs, p, state.get());

  const Scene all = testing::smokeRoomKeyframed(12, kTimes, kSigma);
  const RayTracer tracer_all(all);
  auto state_all = makeCacheState();
  const StudyRun fresh = runStudy(all, tracer_all, staticInstants(all, {0, 10, 20, 25}), state_all.get(), p);
  RenderSettings ref_rs;
  ref_rs.spp = 1024;
  ref_rs.seed = 11;
  ref_rs.threads = 2;
  ref_rs.time = 25;
  const Image ref = renderWithMethod("pt", all, tracer_all, all.camera, ref_rs, CacheParams{}).image;
  const double r_inc = meanLuminance(a.image) / meanLuminance(ref), e_inc = relRmseLuminance(a.image, ref);
  const double r_all = meanLuminance(fresh.frames[3].image) / meanLuminance(ref),
               e_all = relRmseLuminance(fresh.frames[3].image, ref);
  std::printf("appended keyframe: %d extended, %d created, %d reused at t=25 (fresh build: %d); vs pt: incremental ratio %.4f relRMSE "
              "%.4f, all keyframes at once ratio %.4f relRMSE %.4f\n",
              summary["records_extended"].get<int>(), b[0]["records_created"].get<int>(),
              b[0]["records_reused"].get<int>(), fresh.frames[3].stats["records_total"].get<int>(), r_inc, e_inc, r_all,
              e_all);
  const int fresh_created = fresh.frames[3].stats["records_total"].get<int>();
  // Most of the work is reused: the appended keyframe's instant creates well under half of what a
  // fresh build of the study creates.
  EXPECT_LT(2 * b[0]["records_created"].get<int>(), fresh_created);
  // The same frame within the method's accuracy: both are compared with the converged path tracer
  // (at t = 25 the smoke is thick and the volume records read high, ~ +10 % for both; measured
  // incremental 1.098 / 0.153, all at once 1.149 / 0.192).
  EXPECT_LT(std::fabs(r_inc - 1.0), std::fabs(r_all - 1.0) + 0.03);
  EXPECT_LT(e_inc, 1.25 * e_all + 0.01) << "the incremental cache is less accurate than building with every keyframe";
}

}  // namespace
}  // namespace smokevis
