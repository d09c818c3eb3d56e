// The method entry points (cache/render_methods.h) on scenes with smoke: `smokevis illuminance
// --method aric --time T` sees the smoke at T, and the surface-only Ward baselines refuse such scenes
// instead of ignoring the medium; the surface records' settings in smoke (cache/cache_methods.cpp).
#include <gtest/gtest.h>

#include <cmath>

#include "cache/cache_state.h"
#include "cache/render_methods.h"
#include "core/error.h"
#include "tests/cache/volume_test_scenes.h"

using namespace smokevis;
using namespace smokevis::testing;

namespace {
// Light from the lamp above the smoke reaches the floor through 2.2 m of it: thin at t = 0, thick
// at t = 60 s.
Scene thickeningSmoke() { return smokeRoomKeyframed(8, {0.0f, 60.0f}, {0.05f, 1.2f}); }
const std::vector<Sensor> kFloor = {{{2.0f, 0.01f, 2.0f}, {0, 1, 0}}, {{1.0f, 0.01f, 3.0f}, {0, 1, 0}}};

SensorResult at(const std::string& method, const Scene& sc, const RayTracer& tracer, float time, int i,
                CacheState* state = nullptr) {
  RenderSettings rs;
  rs.time = time;
  rs.seed = 5;
  CacheParams p;
  p.record_samples = 1024;
  return irradianceWithMethod(method, sc, tracer, kFloor, 65536, rs, p, state).at(size_t(i));
}
}  // namespace

TEST(IlluminanceWithMethod, AricSeesTheSmokeAtTheRequestedTime) {
  const Scene sc = thickeningSmoke();
  RayTracer tracer(sc);
  auto state = makeCacheState();  // one state for both times, as the daemon keeps it
  for (int i = 0; i < 2; ++i) {
    const SensorResult pt60 = at("pt", sc, tracer, 60.0f, i), pt0 = at("pt", sc, tracer, 0.0f, i);
    ASSERT_GT(pt0.lux, 3.0 * pt60.lux) << "the smoke must matter for the test to say anything";
    const SensorResult a60 = at("aric", sc, tracer, 60.0f, i, state.get());
    const SensorResult a0 = at("aric", sc, tracer, 0.0f, i, state.get());
    // The record at the sensor against pt: 4 standard errors of the difference, and 3 % for the rest.
    auto tol = [](const SensorResult& a, const SensorResult& b) {
      return 4 * std::hypot(a.lux_stderr, b.lux_stderr) + 0.03 * b.lux;
    };
    EXPECT_NEAR(a60.lux, pt60.lux, tol(a60, pt60)) << "sensor " << i;
    EXPECT_NEAR(a0.lux, pt0.lux, tol(a0, pt0)) << "sensor " << i;
  }
}

TEST(IlluminanceWithMethod, WardBaselinesRefuseScenesWithMedia) {
  const Scene sc = thickeningSmoke();
  RayTracer tracer(sc);
  for (const std::string m : {"mdic", "hmdic"}) {
    try {
      at(m, sc, tracer, 60.0f, 0);
      ADD_FAILURE() << m << " accepted a scene with smoke";
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), "method");
      EXPECT_NE(std::string(e.what()).find("smoke"), std::string::npos) << e.what();  // names the medium
      EXPECT_NE(std::string(e.what()).find("aric"), std::string::npos) << e.what();   // and what to use
    }
  }
}

TEST(RenderWithMethod, WardBaselinesRefuseScenesWithMedia) {
  const Scene sc = thickeningSmoke();
  RayTracer tracer(sc);
  RenderSettings rs;
  rs.spp = 1;
  for (const std::string m : {"mdic", "hmdic"})
    EXPECT_THROW(renderWithMethod(m, sc, tracer, sc.camera, rs, CacheParams{}), InputError) << m;
}

// The daemon keeps one CacheState per scene: an illuminance job between two renders of a smoke
// scene (same parameters, same time) adds to the surface records the renders use instead of
// replacing them, and the second render then creates none.
TEST(RenderWithMethod, RenderAndIlluminanceShareTheSurfaceRecords) {
  const Scene sc = thickeningSmoke();
  RayTracer tracer(sc);
  auto state = makeCacheState();
  RenderSettings rs;
  rs.spp = 1;
  rs.time = 30.0f;
  rs.seed = 5;
  CacheParams p;
  p.record_samples = 64;
  Camera cam = sc.camera;
  cam.width = 16;
  cam.height = 12;
  const MethodResult first = renderWithMethod("aric", sc, tracer, cam, rs, p, state.get());
  const size_t after_render = cacheStateStats(*state)["records_by_kind"]["aric.surface"].get<size_t>();
  ASSERT_GT(after_render, 0u);
  irradianceWithMethod("aric", sc, tracer, kFloor, 64, rs, p, state.get());
  const size_t after_sensors = cacheStateStats(*state)["records_by_kind"]["aric.surface"].get<size_t>();
  EXPECT_GE(after_sensors, after_render) << "the illuminance job replaced the render's records";
  const MethodResult second = renderWithMethod("aric", sc, tracer, cam, rs, p, state.get());
  EXPECT_EQ(second.stats["surface_records_created"].get<size_t>(), 0u);
  EXPECT_EQ(second.stats["volume_records_created"].get<size_t>(), 0u);
  EXPECT_EQ(cacheStateStats(*state)["records_by_kind"]["aric.surface"].get<size_t>(), after_sensors);
  // At another time the smoke differs: the surface records are made anew for it.
  rs.time = 60.0f;
  const MethodResult later = renderWithMethod("aric", sc, tracer, cam, rs, p, state.get());
  EXPECT_EQ(later.stats["records_reused"].get<size_t>(), 0u);
  EXPECT_GT(later.stats["surface_records_created"].get<size_t>(), 0u);
}

// docs/method.md "Surface records in smoke": with media, a surface record traces 4 x --record-samples
// paths and its rho test checks against half of --rho; without media both are the user's.
TEST(AricSettings, SurfaceRecordsInSmokeTightenRhoAndSampleMore) {
  CacheParams p;
  p.rho = 0.2;
  p.record_samples = 100;
  const Scene smoke = smokeRoomKeyframed(8, {0.0f}, {0.5f});
  Scene clear = smoke;
  clear.media.clear();
  const AricSettings s = aricSettingsFor(smoke, p, 1), c = aricSettingsFor(clear, p, 1);
  EXPECT_FLOAT_EQ(c.rho, 0.2f);
  EXPECT_EQ(c.samples, 100);
  EXPECT_FLOAT_EQ(s.rho, 0.1f);
  EXPECT_EQ(s.samples, 400);
}
