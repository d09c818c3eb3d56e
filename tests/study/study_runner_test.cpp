// The study runner's cache across instants: with `aric` the records made for one frame serve the
// next (a static scene, the same camera: nothing to create the second time), with `aric-perframe`
// every frame starts from an empty cache (the baseline of issue 8) and, being deterministic,
// recreates exactly the first frame's records and image.
#include "study/study_runner.h"

#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>

#include "cache/render_methods.h"
#include "core/error.h"
#include "core/geometry.h"
#include "study/study.h"
#include "tests/cache/volume_test_scenes.h"
#include "tests/common/test_scenes.h"

namespace smokevis {
namespace {

namespace fs = std::filesystem;

StudyRunResult runTwoFrames(const std::string& method, const Scene& s, const RayTracer& tracer, CacheState* cache,
                            const std::string& times = "[0, 1]", int res = 12) {
  const fs::path out = fs::temp_directory_path() / ("smokevis_study_runner_test_" + method);
  fs::remove_all(out);
  const Study study = parseStudy(nlohmann::json::parse(R"({
    "format": "smokevis-study/1", "name": "two", "scene": "/nonexistent/scene.json",
    "times": )" + times + R"(, "resolution": [)" + std::to_string(res) + ", " + std::to_string(res) +
                                                       R"(], "spp": 1, "seed": 4, "method": ")" + method + R"(",
    "accuracy": {"record_samples": 64},
    "outputs": {"exr": false, "luminance": false, "png": true, "stats": false}})"),
                                 "study.json", "");
  StudyRunOptions opt;
  opt.out_dir = out.string();
  opt.threads = 2;
  StudyRunResult r = runStudy(study, s, tracer, cache, opt);
  fs::remove_all(out);
  return r;
}

int stat(const StudyRunResult& r, size_t frame, const char* key) {
  return r.frames.at(frame).stats.at("method_stats").at(key).get<int>();
}

TEST(StudyRunner, AricCarriesRecordsAcrossInstantsAndAricPerFrameDoesNot) {
  const Scene s = testing::smallCornellLikeBox(12, 12);
  const RayTracer tracer(s);

  auto shared = makeCacheState();
  const StudyRunResult a = runTwoFrames("aric", s, tracer, shared.get());
  ASSERT_EQ(a.frames.size(), 2u);
  const int created0 = stat(a, 0, "records_created");
  ASSERT_GT(created0, 0);
  EXPECT_EQ(stat(a, 0, "records_reused"), 0);
  EXPECT_EQ(stat(a, 1, "records_reused"), stat(a, 0, "records"));
  EXPECT_EQ(stat(a, 1, "records_created"), 0) << "the second instant recreated records the cache already held";
  EXPECT_EQ(a.stats.at("records_reused").get<int>(), stat(a, 0, "records"));

  auto unused = makeCacheState();
  const StudyRunResult p = runTwoFrames("aric-perframe", s, tracer, unused.get());
  ASSERT_EQ(p.frames.size(), 2u);
  EXPECT_EQ(p.stats.at("method"), "aric-perframe");
  for (size_t f = 0; f < 2; ++f) {
    EXPECT_EQ(stat(p, f, "records_reused"), 0) << "frame " << f;
    EXPECT_EQ(stat(p, f, "records_created"), created0) << "frame " << f;
  }
  EXPECT_EQ(cacheStateStats(*unused).at("records").get<int>(), 0) << "aric-perframe filled the study's cache";
}

// On smoke with keyframes `aric` is the spatio-temporal cache: records built once for the study's
// instants serve the later ones, where `aric-perframe` recreates them at every frame.
TEST(StudyRunner, AricOnKeyframedSmokeIsSpatioTemporalAndCreatesFewerRecordsThanPerFrame) {
  const Scene s = testing::smokeRoomKeyframed(8, {0, 10, 20}, {0.15f, 0.3f, 0.45f});
  const RayTracer tracer(s);
  auto cache = makeCacheState();
  const StudyRunResult a = runTwoFrames("aric", s, tracer, cache.get(), "[0, 3, 6, 9]", 8);
  ASSERT_EQ(a.frames.size(), 4u);
  EXPECT_EQ(a.stats.at("cache"), "spatio-temporal");
  EXPECT_EQ(cacheStateStats(*cache).at("records_by_kind").at("aric.spatiotemporal.surface").get<int>(),
            a.stats.at("records_created").get<int>() - a.stats.at("totals").at("volume_records_created").get<int>());
  auto unused = makeCacheState();
  const StudyRunResult p = runTwoFrames("aric-perframe", s, tracer, unused.get(), "[0, 3, 6, 9]", 8);
  ASSERT_EQ(p.frames.size(), 4u);
  const int st_created = a.stats.at("records_created").get<int>(), pf_created = p.stats.at("records_created").get<int>();
  std::printf("records created over 4 instants: spatio-temporal %d, per-frame %d\n", st_created, pf_created);
  ASSERT_GT(st_created, 0);
  EXPECT_LT(2 * st_created, pf_created);
  for (size_t f = 1; f < 4; ++f) EXPECT_GT(stat(a, f, "records_reused"), stat(a, f, "records_created")) << f;
}

TEST(StudyRunner, UnknownMethodNamesTheAvailableOnes) {
  try {
    checkMethod("aric-per-frame", "s.json");
    FAIL() << "accepted an unknown method";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("aric-perframe"), std::string::npos) << m;
    EXPECT_NE(m.find("s.json"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace smokevis
