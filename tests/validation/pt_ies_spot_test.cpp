// A spot light with an IES LM-63 file, loaded through the scene JSON: illuminance on the floor
// under the beam must be I(gamma, C) cos(theta) / d^2 (CIE 171 TC 5.1), with gamma and C computed
// here independently from the documented luminaire frame (docs/scene-format.md: nadir = aim
// direction, C = 0 along c0_direction, C = 90 along c0 x axis).
#include <gtest/gtest.h>

#include <cmath>

#include "cache/render_methods.h"
#include "core/geometry.h"
#include "core/ies.h"
#include "core/scene_loader.h"

using namespace smokevis;

TEST(Validation, IesSpotLightUnderTheBeam) {
  const std::string ies = std::string(SMOKEVIS_SOURCE_DIR) + "/tests/data/ies/asymmetric.ies";
  const std::string json = R"({
    "format": "smokevis-scene/1",
    "materials": {"black": {"reflectance": {"constant": 0.0}}},
    "objects": [{"type": "quad", "material": "black",
                 "vertices": [[-10, 0, -10], [-10, 0, 10], [10, 0, 10], [10, 0, -10]]}],
    "lights": [{"type": "spot", "position": [0.2, 3.0, -0.1], "aim": [0.2, 0.0, -0.1], "c0_direction": [1, 0, 0],
                "ies": ")" + ies + R"(", "spectrum": {"illuminant": "A"}}],
    "camera": {"position": [0, 1, 5], "look_at": [0, 0, 0], "vfov": 40}
  })";
  const Scene scene = loadSceneFromString(json, SMOKEVIS_SOURCE_DIR, "ies_spot.json");
  const auto profile = loadIes(ies);
  const RayTracer tracer(scene);
  const Vec3d light(0.2, 3.0, -0.1), axis(0, -1, 0), c0(1, 0, 0), c90 = cross(c0, axis);
  std::vector<Sensor> sensors;
  for (const Vec3 p : {Vec3{0.2f, 0, -0.1f}, Vec3{1.2f, 0, -0.1f}, Vec3{0.2f, 0, 1.4f}, Vec3{-1.1f, 0, 0.6f},
                       Vec3{1.7f, 0, -1.9f}, Vec3{-0.4f, 0, -2.2f}, Vec3{2.5f, 0, 1.0f}})
    sensors.push_back({p, {0, 1, 0}});
  RenderSettings rs;
  const auto res = irradianceWithMethod("pt", scene, tracer, sensors, 16, rs, CacheParams{});
  for (size_t i = 0; i < sensors.size(); ++i) {
    const Vec3d w = normalize(Vec3d(sensors[i].p) - light);  // from the luminaire towards the sensor
    const double d2 = lengthSquared(Vec3d(sensors[i].p) - light);
    const double gamma = std::acos(dot(w, axis)) * 180 / M_PI;
    double c = std::atan2(dot(w, c90), dot(w, c0)) * 180 / M_PI;
    if (c < 0) c += 360;
    const double I = profile->candelaAt(gamma, c);
    const double ref = I * dot(-w, Vec3d(0, 1, 0)) / d2;
    SCOPED_TRACE("sensor " + std::to_string(i) + " gamma " + std::to_string(gamma) + " C " + std::to_string(c));
    ASSERT_GT(ref, 0);
    EXPECT_NEAR(res[i].lux, ref, 0.01 * ref);
    EXPECT_LE(res[i].lux_stderr, 0.003 * ref);  // delta light: NEE is exact, the error is 0
  }
  // The distribution is asymmetric: sensors at the same gamma but different C differ.
  EXPECT_GT(std::fabs(res[1].lux - res[2].lux), 0.05 * res[1].lux);
}
