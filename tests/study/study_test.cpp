// Study parsing and validation: every error names the file and the JSON path.
#include "study/study.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/media.h"
#include "core/scene_loader.h"
#include "study/sign_view.h"
#include "study/visibility_classic.h"

using namespace smokevis;
using nlohmann::json;

namespace {

json minimal() {
  return json::parse(R"({"format": "smokevis-study/1", "scene": "scene.json", "times": [0]})");
}

// The JSON path the InputError names (or "" when parsing succeeds).
std::string errorField(const json& j) {
  try {
    parseStudy(j, "s.json", "/base");
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "s.json");
    return e.field();
  }
  return "";
}

}  // namespace

TEST(Study, MinimalDefaults) {
  const Study s = parseStudy(minimal(), "s.json", "/base/dir");
  EXPECT_EQ(s.scene.path, "/base/dir/scene.json");
  EXPECT_TRUE(s.scene.id.empty());
  EXPECT_EQ(s.method, "pt");
  EXPECT_EQ(s.spp, 16);
  EXPECT_EQ(s.edge_spp, -1);  // automatic edge samples (RenderSettings::edge_spp)
  ASSERT_EQ(s.times.size(), 1u);
  EXPECT_TRUE(s.camera.keys.empty());
  EXPECT_EQ(s.name, "dir");
}

TEST(Study, TimesRangeIncludesEnd) {
  json j = minimal();
  j["times"] = {{"start", 0}, {"end", 1}, {"step", 0.1}};
  const Study s = parseStudy(j, "s.json", "/b");
  ASSERT_EQ(s.times.size(), 11u);
  EXPECT_DOUBLE_EQ(s.times.front(), 0.0);
  EXPECT_NEAR(s.times.back(), 1.0, 1e-12);
}

TEST(Study, TimesListSortedChronologically) {
  json j = minimal();
  j["times"] = {30, 0, 12.5};
  const Study s = parseStudy(j, "s.json", "/b");
  EXPECT_EQ(s.times, (std::vector<double>{0, 12.5, 30}));
}

TEST(Study, ErrorsNameTheJsonPath) {
  json j = minimal();
  j["times"] = {0, 0};
  EXPECT_EQ(errorField(j), "/times");
  j = minimal();
  j["times"] = {0, -1};
  EXPECT_EQ(errorField(j), "/times/1");
  j = minimal();
  j["spp"] = 0;
  EXPECT_EQ(errorField(j), "/spp");
  j = minimal();
  j["edge_spp"] = -1;  // absent means automatic; written, it is a count (0 = none)
  EXPECT_EQ(errorField(j), "/edge_spp");
  j = minimal();
  j["resolution"] = {16, 2.5};
  EXPECT_EQ(errorField(j), "/resolution/1");
  j = minimal();
  j["colour"] = "red";
  EXPECT_EQ(errorField(j), "/colour");
  j = minimal();
  j["format"] = "smokevis-study/2";
  EXPECT_EQ(errorField(j), "/format");
  j = minimal();
  j.erase("times");
  EXPECT_EQ(errorField(j), "/times");
  j = minimal();
  j["accuracy"] = {{"rho", -1}};
  EXPECT_EQ(errorField(j), "/accuracy/rho");
  j = minimal();
  j["accuracy"] = {{"volume_zone", "sphere"}};
  EXPECT_EQ(errorField(j), "/accuracy/volume_zone");
  j["accuracy"] = {{"volume_zone", 1}};
  EXPECT_EQ(errorField(j), "/accuracy/volume_zone");
  j = minimal();
  j["camera"] = {{"keys", {{{"t", 0}, {"position", {0, 0, 0}}, {"look_at", {0, 0, 1}}},
                           {{"t", 0}, {"position", {0, 0, 0}}, {"look_at", {0, 0, 1}}}}}};
  EXPECT_EQ(errorField(j), "/camera/keys/1/t");
  j = minimal();
  j["camera"] = {{"position", {1, 2, 3}}, {"look_at", {1, 2, 3}}};
  EXPECT_EQ(errorField(j), "/camera/look_at");
  j = minimal();
  j["camera"] = {{"position", {0, 0, 0}}, {"direction", {0, 1, 0}}};  // up defaults to +y: parallel
  EXPECT_EQ(errorField(j), "/camera/up");
}

TEST(Study, NonFiniteNumbersRefused) {
  // NaN is not JSON: a parse error naming the file.
  try {
    parseStudyText(R"({"format": "smokevis-study/1", "scene": "a.json", "times": [NaN]})", "nan.json", "/b");
    FAIL() << "NaN accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "nan.json");
    EXPECT_NE(std::string(e.what()).find("NaN"), std::string::npos);
  }
  // An overflowing literal parses to infinity in nlohmann::json; the validator refuses it.
  json j = minimal();
  j["camera"] = {{"position", {0, 0, std::numeric_limits<double>::infinity()}}, {"look_at", {0, 0, 1}}};
  EXPECT_EQ(errorField(j), "/camera/position/2");
  try {
    parseStudyText(R"({"format": "smokevis-study/1", "scene": "a.json", "times": [1e999]})", "inf.json", "/b");
    FAIL() << "1e999 accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "inf.json");
  }
}

// A key given twice (nlohmann::json would keep the last silently) is refused at its path.
TEST(Study, DuplicateKeysRefused) {
  try {
    parseStudyText(R"({"format": "smokevis-study/1", "scene": "a.json", "times": [0], "spp": 1, "spp": 2})", "dk.json",
                   "/b");
    FAIL() << "duplicate spp accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "dk.json");
    EXPECT_EQ(e.field(), "/spp");
    EXPECT_NE(std::string(e.what()).find("duplicate key"), std::string::npos) << e.what();
  }
}

TEST(Study, SceneById) {
  json j = minimal();
  j["scene"] = {{"id", "cornell"}};
  const Study s = parseStudy(j, "s.json", "");
  EXPECT_EQ(s.scene.id, "cornell");
  EXPECT_TRUE(s.scene.path.empty());
  // A relative path with no study file to resolve it against (what the daemon receives) is refused.
  EXPECT_EQ(errorField(minimal()), "");
  try {
    parseStudy(minimal(), "submit", "");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "/scene");
  }
}

TEST(Study, CameraPathLinearInterpolation) {
  json j = minimal();
  j["camera"] = {{"keys",
                  {{{"t", 0}, {"position", {0, 0, 0}}, {"direction", {0, 0, 1}}, {"vfov_degrees", 40}},
                   {{"t", 10}, {"position", {10, 0, 0}}, {"direction", {1, 0, 0}}, {"vfov_degrees", 60}}}}};
  const Study s = parseStudy(j, "s.json", "/b");
  Camera scene_cam;
  scene_cam.width = 8;
  scene_cam.height = 4;
  const Camera c = s.camera.at(5, scene_cam, 0, 0);
  EXPECT_NEAR(c.position.x, 5.0f, 1e-6f);
  EXPECT_NEAR(c.vfov_degrees, 50.0f, 1e-5f);
  const Vec3 fwd = normalize(c.look_at - c.position);
  EXPECT_NEAR(fwd.x, std::sqrt(0.5f), 1e-5f);  // nlerp halfway between +z and +x
  EXPECT_NEAR(fwd.z, std::sqrt(0.5f), 1e-5f);
  EXPECT_EQ(c.width, 8);
  // Held before the first and after the last key.
  EXPECT_NEAR(s.camera.at(-1, scene_cam, 0, 0).position.x, 0.0f, 0);
  EXPECT_NEAR(s.camera.at(99, scene_cam, 16, 16).position.x, 10.0f, 0);
  EXPECT_EQ(s.camera.at(99, scene_cam, 16, 12).height, 12);
}

TEST(Study, FixedCameraUsesSceneFovWhenOmitted) {
  json j = minimal();
  j["camera"] = {{"position", {1, 2, 3}}, {"look_at", {1, 2, 4}}};
  const Study s = parseStudy(j, "s.json", "/b");
  Camera scene_cam;
  scene_cam.vfov_degrees = 33;
  const Camera c = s.camera.at(7, scene_cam, 0, 0);
  EXPECT_EQ(c.vfov_degrees, 33.0f);
  EXPECT_EQ(c.position, Vec3(1, 2, 3));
}

TEST(Study, CanonicalJsonRoundTrips) {
  json j = minimal();
  j["scene"] = {{"id", "x"}};
  j["camera"] = {{"keys",
                  {{{"t", 0}, {"position", {0, 0, 0}}, {"look_at", {0, 0, 1}}},
                   {{"t", 2}, {"position", {1, 0, 0}}, {"look_at", {1, 0, 1}}, {"up", {0, 0.5, 0}}}}}};
  j["times"] = {{"start", 0}, {"end", 2}, {"step", 0.5}};
  j["resolution"] = {16, 8};
  j["spp"] = 3;
  j["edge_spp"] = 0;
  j["seed"] = 42;
  j["outputs"] = {{"png", false}};
  j["accuracy"] = {{"chi", 0.02}, {"volume_zone", "sphere-harmonic"}};
  const Study a = parseStudy(j, "s.json", "");
  EXPECT_EQ(a.params.volume_zone, VolumeZone::SphereHarmonic);
  EXPECT_EQ(parseStudy(minimal(), "s.json", "/b").params.volume_zone, VolumeZone::Adaptive);
  const Study b = parseStudy(studyToJson(a), "again", "");
  EXPECT_EQ(b.times, a.times);
  EXPECT_EQ(b.spp, 3);
  EXPECT_EQ(b.edge_spp, 0);
  EXPECT_EQ(b.seed, 42u);
  EXPECT_EQ(b.width, 16);
  EXPECT_FALSE(b.outputs.png);
  EXPECT_EQ(b.params.volume_zone, VolumeZone::SphereHarmonic);
  EXPECT_EQ(b.params.chi, 0.02);
  ASSERT_EQ(b.camera.keys.size(), 2u);
  EXPECT_EQ(b.camera.keys[1].up, a.camera.keys[1].up);
  EXPECT_EQ(studyToJson(b), studyToJson(a));
}

TEST(Study, FrameStemsSortChronologically) {
  EXPECT_EQ(frameStem(3, 12.5), "frame_0003_t012.500");
  EXPECT_LT(frameStem(9, 99.0), frameStem(10, 100.0));
}

// The visibility block: signs and routes from a file next to the study or inline, validated up front.
TEST(StudyVisibility, ParsedValidatedAndErrorsNamed) {
  json j = minimal();
  j["visibility"] = json::parse(R"({"signs_routes": {"signs": [{"id": "E", "type": "emitting", "position": [0, 0, 0],
      "omni": true}], "routes": [{"points": [[1, 0, 0]]}]}, "threshold": 0.02, "resolution": [16, 24], "spp": 3})");
  const Study s = parseStudy(j, "s.json", "/base");
  EXPECT_TRUE(s.visibility.enabled);
  EXPECT_EQ(s.visibility.threshold, 0.02);
  EXPECT_EQ(s.visibility.width, 16);
  EXPECT_EQ(s.visibility.height, 24);
  EXPECT_EQ(s.visibility.spp, 3);
  EXPECT_FALSE(parseStudy(minimal(), "s.json", "/base").visibility.enabled);
  j["visibility"]["resolution"] = json::array({16});
  EXPECT_EQ(errorField(j), "/visibility/resolution");
  j["visibility"].erase("resolution");
  j["visibility"]["speed"] = 1;
  EXPECT_EQ(errorField(j), "/visibility/speed");
  j["visibility"].erase("speed");
  j["visibility"].erase("signs_routes");
  EXPECT_EQ(errorField(j), "/visibility/signs_routes");
  // A bad sign is reported at its path inside the signs-and-routes document.
  j["visibility"]["signs_routes"] = json::parse(R"({"signs": [{"id": "E", "type": "glowing", "position": [0, 0, 0],
      "omni": true}], "routes": [{"points": [[1, 0, 0]]}]})");
  EXPECT_EQ(errorField(j), "/visibility/signs_routes/signs/0/type");
}

// The bundled FDS study: its instants are the scene's smoke keyframes (the PLOT3D dumps), and its
// signs name objects of the scene (so both metrics run for both signs).
TEST(StudyVisibility, BundledFdsCorridorStudy) {
  const Study s = loadStudy(std::string(SMOKEVIS_SOURCE_DIR) + "/scenes/fds-corridor/study.json");
  ASSERT_TRUE(s.visibility.enabled);
  const Scene scene = loadScene(s.scene.path);
  ASSERT_EQ(scene.media.size(), 1u);
  const auto& kfs = scene.media[0]->keyframes();
  ASSERT_EQ(s.times.size(), kfs.size());
  for (size_t i = 0; i < kfs.size(); ++i) EXPECT_EQ(float(s.times[i]), kfs[i].time) << i;
  const SignsRoutes sr = parseSignsRoutes(s.visibility.signs_routes, s.visibility.signs_routes_file);
  ASSERT_EQ(sr.signs.size(), 2u);
  for (const Sign& sign : sr.signs) {
    ASSERT_FALSE(sign.object.empty()) << sign.id;
    EXPECT_NO_THROW(signSurfaceFromScene(scene, sign.object)) << sign.id;
  }
  ASSERT_EQ(sr.routes.size(), 1u);
  EXPECT_EQ(sr.routes[0].points().size(), 19u);  // 0.5 ... 9.5 m every 0.5 m
}
