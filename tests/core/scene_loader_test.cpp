#include "core/scene_loader.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/media.h"
#include "tests/core/fds_test_case.h"

using namespace smokevis;
using nlohmann::json;

namespace {

const double kPiD = 3.14159265358979323846;
const std::string kData = std::string(SMOKEVIS_SOURCE_DIR) + "/tests/data/scenes";

// A valid base scene; tests patch it.
json baseScene() {
  return json::parse(R"({
    "format": "smokevis-scene/1",
    "materials": {"grey": {"reflectance": {"constant": 0.5}}},
    "objects": [
      {"type": "quad", "material": "grey", "vertices": [[0,0,0],[1,0,0],[1,1,0],[0,1,0]]}
    ],
    "camera": {"position": [0.5, 0.5, 3], "look_at": [0.5, 0.5, 0], "vfov": 40}
  })");
}

Scene load(const json& j) { return loadSceneFromString(j.dump(), kData, "test.json"); }

// The scene must be refused with an InputError naming bad.json, `path`, and containing `what`.
void expectError(const std::string& text, const std::string& path, const std::string& what) {
  try {
    loadSceneFromString(text, kData, "bad.json");
    ADD_FAILURE() << "no error for " << path << ": " << text;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.file(), "bad.json") << msg;
    EXPECT_EQ(e.field(), path) << msg;
    EXPECT_EQ(msg.rfind("bad.json", 0), 0u) << msg;
    if (!path.empty()) {
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
    }
    EXPECT_NE(msg.find(what), std::string::npos) << "message: " << msg << "\nexpected to contain: " << what;
  }
}
void expectErrorJ(const json& j, const std::string& path, const std::string& what) { expectError(j.dump(), path, what); }

}  // namespace

TEST(SceneLoader, MinimalSceneFromFile) {
  Scene s = loadScene(kData + "/minimal.json");
  EXPECT_EQ(s.name, "minimal");
  EXPECT_EQ(s.mesh.triangles.size(), 2u);
  ASSERT_EQ(s.materials.size(), 1u);
  EXPECT_FLOAT_EQ(s.materials[0].reflectance[20], 0.5f);
  ASSERT_EQ(s.lights.size(), 1u);
  const Light& l = s.lights[0];
  EXPECT_EQ(l.kind, LightKind::Point);
  EXPECT_DOUBLE_EQ(l.intensity_cd, 100);
  EXPECT_NEAR(photometric(l.spectrum), 1.0, 1e-5);  // spectrum of 1 cd
  EXPECT_FLOAT_EQ(s.camera.vfov_degrees, 40);
  EXPECT_EQ(s.camera.width, 256);
  EXPECT_EQ(s.camera.height, 256);
}

TEST(SceneLoader, MillimetreUnits) {
  json j = baseScene();
  j["units"] = "mm";
  j["objects"][0]["vertices"] = json::parse("[[0,0,0],[1000,0,0],[1000,500,0],[0,500,0]]");
  j["camera"] = json::parse(R"({"position": [500, 250, 3000], "look_at": [500, 250, 0], "vfov": 30})");
  j["lights"] = json::parse(R"([{"type": "point", "position": [100, 200, 300], "intensity": 5, "spectrum": {"constant": 1}}])");
  Scene s = load(j);
  EXPECT_NEAR(s.mesh.positions[2].x, 1.0, 1e-6);
  EXPECT_NEAR(s.mesh.positions[2].y, 0.5, 1e-6);
  EXPECT_NEAR(s.mesh.area(0) + s.mesh.area(1), 0.5, 1e-6);
  EXPECT_NEAR(s.camera.position.z, 3.0, 1e-6);
  EXPECT_NEAR(s.camera.look_at.x, 0.5, 1e-6);
  EXPECT_NEAR(s.lights[0].position.y, 0.2, 1e-6);
  EXPECT_NEAR(s.lights[0].position.z, 0.3, 1e-6);
  EXPECT_DOUBLE_EQ(s.units_to_metres, 1e-3);
  EXPECT_DOUBLE_EQ(load(baseScene()).units_to_metres, 1.0);
}

TEST(SceneLoader, TransformScaleThenRotateThenTranslate) {
  json j = baseScene();
  j["objects"][0]["transform"] = json::parse(R"({"scale": 2, "rotate": {"axis": [0,0,1], "degrees": 90}, "translate": [1,0,0]})");
  Scene s = load(j);
  // (1,0,0) -> scale (2,0,0) -> rotate 90 about z (0,2,0) -> translate (1,2,0)
  EXPECT_NEAR(s.mesh.positions[1].x, 1, 1e-6);
  EXPECT_NEAR(s.mesh.positions[1].y, 2, 1e-6);
  EXPECT_NEAR(s.mesh.positions[1].z, 0, 1e-6);
  // (1,1,0) -> (2,2,0) -> (-2,2,0) -> (-1,2,0)
  EXPECT_NEAR(s.mesh.positions[2].x, -1, 1e-6);
  EXPECT_NEAR(s.mesh.positions[2].y, 2, 1e-6);
  EXPECT_NEAR(s.mesh.area(0) + s.mesh.area(1), 4, 1e-5);

  // The same as a 4x4 matrix (row-major, p' = M p).
  json k = baseScene();
  k["objects"][0]["transform"] = json::parse(R"({"matrix": [[0,-2,0,1],[2,0,0,0],[0,0,2,0],[0,0,0,1]]})");
  Scene m = load(k);
  for (int i = 0; i < 4; ++i)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(m.mesh.positions[i][c], s.mesh.positions[i][c], 1e-6);

  // Rotations listed in an array apply in order: 90 about x then 90 about z maps +y -> +z -> +z.
  json r = baseScene();
  r["objects"][0]["transform"] = json::parse(R"({"rotate": [{"axis": [1,0,0], "degrees": 90}, {"axis": [0,0,1], "degrees": 90}]})");
  Scene rs = load(r);
  EXPECT_NEAR(rs.mesh.positions[3].z, 1, 1e-6);  // (0,1,0)
  EXPECT_NEAR(rs.mesh.positions[1].y, 1, 1e-6);  // (1,0,0) -> (1,0,0) -> (0,1,0)
}

TEST(SceneLoader, MirrorTransformKeepsTheFrontSide) {
  json j = baseScene();  // front normal +z
  j["objects"][0]["transform"] = json::parse(R"({"scale": [-1, 1, 1]})");
  Scene s = load(j);
  EXPECT_GT(s.mesh.geometricNormal(0).z, 0);
  EXPECT_GT(s.mesh.geometricNormal(1).z, 0);
}

TEST(SceneLoader, EmitterLuminance) {
  json j = baseScene();
  j["objects"][0]["emission"] = json::parse(R"({"luminance": 1000, "spectrum": {"illuminant": "D65"}})");
  Scene s = load(j);
  ASSERT_EQ(s.lights.size(), 1u);
  const Light& l = s.lights[0];
  EXPECT_EQ(l.kind, LightKind::Area);
  EXPECT_NEAR(photometric(l.spectrum), 1000, 1e-5 * 1000);
  EXPECT_EQ(l.tri_begin, 0u);
  EXPECT_EQ(l.tri_count, 2u);
  EXPECT_NEAR(l.area, 1.0, 1e-6);
  EXPECT_FALSE(l.two_sided);
  EXPECT_EQ(s.mesh.light[0], 0);
  EXPECT_EQ(s.mesh.light[1], 0);
  // relative shape of D65 preserved
  const Spectrum d65 = illuminantD65();
  EXPECT_NEAR(l.spectrum[5] / l.spectrum[20], d65[5] / d65[20], 1e-5);
}

TEST(SceneLoader, EmitterFluxOneAndTwoSided) {
  json j = baseScene();
  j["objects"][0]["vertices"] = json::parse("[[0,0,0],[0.5,0,0],[0.5,0.2,0],[0,0.2,0]]");  // A = 0.1 m^2
  j["objects"][0]["emission"] = json::parse(R"({"flux": 500, "spectrum": {"blackbody": 3000}})");
  j["objects"].push_back(j["objects"][0]);
  j["objects"][1]["emission"]["two_sided"] = true;
  j["objects"][1]["transform"] = json::parse(R"({"translate": [0, 0, 1]})");
  Scene s = load(j);
  ASSERT_EQ(s.lights.size(), 2u);
  EXPECT_NEAR(s.lights[0].area, 0.1, 1e-6);
  EXPECT_NEAR(photometric(s.lights[0].spectrum) * kPiD * s.lights[0].area, 500, 500 * 1e-5);
  EXPECT_TRUE(s.lights[1].two_sided);
  EXPECT_NEAR(photometric(s.lights[1].spectrum) * 2 * kPiD * s.lights[1].area, 500, 500 * 1e-5);
  EXPECT_EQ(s.lights[1].tri_begin, 2u);
  EXPECT_EQ(s.mesh.light[2], 1);
  EXPECT_EQ(s.mesh.light[3], 1);
}

TEST(SceneLoader, EmitterAbsoluteRadiance) {
  json j = baseScene();
  j["objects"][0]["emission"] = json::parse(R"({"spectrum": {"constant": 0.01}, "radiance_scale": 3})");
  Scene s = load(j);
  EXPECT_FLOAT_EQ(s.lights[0].spectrum[0], 0.03f);
  EXPECT_FLOAT_EQ(s.lights[0].spectrum[40], 0.03f);
}

TEST(SceneLoader, SunIlluminance) {
  json j = baseScene();
  j["lights"] = json::parse(R"([{"type": "sun", "direction": [0, -2, -2], "illuminance": 100000, "spectrum": {"illuminant": "D65"}},
                                {"type": "directional", "direction": [0, 0, -1], "illuminance": 10, "spectrum": {"blackbody": 6500}}])");
  Scene s = load(j);
  ASSERT_EQ(s.lights.size(), 2u);
  EXPECT_EQ(s.lights[0].kind, LightKind::Directional);
  EXPECT_NEAR(photometric(s.lights[0].spectrum), 1e5, 1e5 * 1e-5);
  EXPECT_NEAR(s.lights[0].direction.y, -std::sqrt(0.5), 1e-6);
  EXPECT_NEAR(s.lights[0].direction.z, -std::sqrt(0.5), 1e-6);
  EXPECT_NEAR(photometric(s.lights[1].spectrum), 10, 1e-4);
}

TEST(SceneLoader, SpotWithIesFrameAndCandela) {
  json j = baseScene();
  j["lights"] = json::parse(R"([{"type": "spot", "position": [0, 3, 0], "aim": [0, 0, 0],
                                 "ies": "../ies/asymmetric.ies", "spectrum": {"illuminant": "A"}}])");
  Scene s = load(j);
  const Light& l = s.lights[0];
  EXPECT_EQ(l.kind, LightKind::Spot);
  ASSERT_TRUE(l.ies);
  EXPECT_NEAR(photometric(l.spectrum), 1.0, 1e-5);
  EXPECT_NEAR(l.frame.z.y, 1, 1e-6);  // frame.z = -nadir; the axis points down
  EXPECT_NEAR(l.frame.x.x, 1, 1e-6);  // C = 0 along world +x by default
  // straight down: gamma 0 -> 200 cd; down and towards world -z is C = 90 (frame.y = z x x = -z)
  EXPECT_NEAR(l.ies->candelaAt(l.frame.toLocal(Vec3(0, -1, 0))), 200, 1e-3);
  EXPECT_NEAR(l.ies->candelaAt(l.frame.toLocal(normalize(Vec3(0, -1, -1)))), 300, 1e-2);
  EXPECT_NEAR(l.ies->candelaAt(l.frame.toLocal(normalize(Vec3(-1, -1, 0)))), 240, 1e-2);  // C = 180

  // c0_direction turns the distribution about the axis.
  j["lights"][0]["c0_direction"] = {0, 0, -1};
  Scene t = load(j);
  EXPECT_NEAR(t.lights[0].ies->candelaAt(t.lights[0].frame.toLocal(normalize(Vec3(0, -1, -1)))), 160, 1e-2);  // C = 0
}

TEST(SceneLoader, PointFluxAndIesFluxRescale) {
  json j = baseScene();
  j["lights"] = json::parse(R"([{"type": "point", "position": [0, 1, 0], "flux": 800, "spectrum": {"illuminant": "A"}},
                                {"type": "spot", "position": [0, 3, 0], "direction": [0, -1, 0], "ies": "../ies/isotropic.ies",
                                 "flux": 1000, "spectrum": {"illuminant": "A"}}])");
  Scene s = load(j);
  EXPECT_NEAR(s.lights[0].intensity_cd * 4 * kPiD, 800, 1e-9);
  EXPECT_NEAR(s.lights[1].ies->total_lumens, 1000, 1e-9);
  EXPECT_NEAR(s.lights[1].ies->candelaAt(30, 10), 1000 / (4 * kPiD), 1e-9);  // isotropic file: I = flux / 4 pi
  j["lights"][0]["intensity"] = 3;
  expectErrorJ(j, "/lights/0/intensity", "exactly one of");
}

TEST(SceneLoader, SpotWithCone) {
  json j = baseScene();
  j["lights"] = json::parse(R"([{"type": "spot", "position": [0, 3, 0], "direction": [0, -1, 0], "intensity": 800,
                                 "cone": {"inner": 20, "outer": 30}, "spectrum": {"blackbody": 2700}}])");
  Scene s = load(j);
  const Light& l = s.lights[0];
  EXPECT_FALSE(l.ies);
  EXPECT_DOUBLE_EQ(l.intensity_cd, 800);
  EXPECT_NEAR(l.cos_inner, std::cos(20 * kPiD / 180), 1e-6);
  EXPECT_NEAR(l.cos_outer, std::cos(30 * kPiD / 180), 1e-6);
  EXPECT_NEAR(l.frame.z.y, 1, 1e-6);
}

TEST(SceneLoader, SpectrumForms) {
  json j = baseScene();
  j["spectra"] = json::parse(R"({
      "ramp": {"csv": "spectra.csv", "column": "ramp"},
      "tab": {"table": {"nm": [380, 780], "values": [0.2, 0.6]}},
      "pinkish": {"rgb": [0.9, 0.5, 0.5]},
      "half": {"constant": 0.5, "scale": 0.5}
  })");
  j["materials"] = json::parse(R"({"a": {"reflectance": "ramp"}, "b": {"reflectance": "tab"},
      "c": {"reflectance": "pinkish"}, "d": {"reflectance": "half"}, "e": {"reflectance": {"rgb": [1, 1, 1]}},
      "grey": {"reflectance": {"constant": 0.5}}})");
  Scene s = load(j);
  ASSERT_EQ(s.materials.size(), 6u);
  // materials are an object: sorted by name
  EXPECT_EQ(s.materials[0].name, "a");
  EXPECT_NEAR(s.materials[0].reflectance[20], 0.4, 1e-5);  // linear 0 -> 0.8 over 380..780, at 580
  EXPECT_NEAR(s.materials[1].reflectance[20], 0.4, 1e-5);
  EXPECT_GT(s.materials[2].reflectance[40], s.materials[2].reflectance[15]);  // red end higher
  EXPECT_NEAR(s.materials[3].reflectance[3], 0.25, 1e-6);
  EXPECT_NEAR(s.materials[4].reflectance[10], 1.0, 1e-6);
  EXPECT_EQ(s.materials[s.mesh.material[0]].name, "grey");
}

TEST(SceneLoader, ObjWithPerFaceMaterialsAndDefault) {
  json j = baseScene();
  j["materials"]["white"] = json::parse(R"({"reflectance": {"constant": 0.8}})");
  j["objects"] = json::parse(R"([{"type": "obj", "file": "square.obj", "name": "sq"},
                                 {"type": "obj", "file": "plain.obj", "material": "white", "transform": {"translate": [0, 0, 5]}}])");
  Scene s = load(j);
  ASSERT_EQ(s.mesh.triangles.size(), 4u);
  ASSERT_EQ(s.materials.size(), 2u);
  EXPECT_EQ(s.materials[s.mesh.material[0]].name, "white");
  EXPECT_EQ(s.materials[s.mesh.material[1]].name, "grey");
  EXPECT_EQ(s.object_names[0], "sq");
  EXPECT_EQ(s.mesh.object[2], 1u);
  EXPECT_NEAR(s.mesh.area(2) + s.mesh.area(3), 2.0, 1e-6);
  EXPECT_NEAR(s.mesh.positions[s.mesh.triangles[2].v[0]].z, 5, 1e-6);
}

// tinyobjloader reads a coordinate it cannot parse as 0 (found by fuzzing): "v nan 0 0" moved
// the vertex to the origin without a word. Refused, naming the OBJ, the line and the word.
TEST(SceneLoader, ObjVerticesMustBeThreeFiniteNumbers) {
  const std::string dir = testing::TempDir() + "/obj_vertices";
  std::filesystem::create_directories(dir);
  json j = baseScene();
  j["objects"] = json::parse(R"([{"type": "obj", "file": "v.obj", "material": "grey"}])");
  const std::string faces = "f 1 2 3\n";
  // Valid: a w coordinate, vertex colours, tabs, CRLF, a trailing comment, +, leading-dot and
  // exponent forms.
  std::ofstream(dir + "/v.obj") << "# ok\nv 0 0 0\r\nv 1 0 0 1\nv\t0 1 0 0.5 0.5 0.5\nvn 0 0 1\n"
                                << "v +1.5e-3 .5 -.5 # comment\n" << faces;
  EXPECT_EQ(loadSceneFromString(j.dump(), dir, "s.json").mesh.triangles.size(), 1u);
  for (const auto& [obj, word] : std::vector<std::pair<std::string, std::string>>{
           {"v 0 0 0\nv nan 0 0\nv 0 1 0\n", "line 2: vertex coordinate 'nan'"},
           {"v 0 0 0\nv 1 0 0\nv 0 1e999 0\n", "line 3: vertex coordinate '1e999'"},
           {"v 0 0 0\nv 1,5 0 0\nv 0 1 0\n", "line 2: vertex coordinate '1,5'"},
           {"v 0 0 0\nv 1 0\nv 0 1 0\n", "line 2: a vertex needs three coordinates"},
           {"v 0 0 0\n  v nan 0 0\nv 0 1 0\n", "line 2: vertex coordinate 'nan'"},  // leading blanks
           {"v 0 0 0\r\nv 0x1p3 0 0\r\nv 0 1 0\r\n", "line 2: vertex coordinate '0x1p3'"}}) {  // hex
    std::ofstream(dir + "/v.obj") << obj << faces;
    try {
      loadSceneFromString(j.dump(), dir, "s.json");
      ADD_FAILURE() << "accepted: " << obj;
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), "/objects/0/file") << e.what();
      EXPECT_NE(std::string(e.what()).find("OBJ 'v.obj' " + word), std::string::npos) << e.what();
    }
  }
}

TEST(SceneLoader, CornellBox) {
  Scene s = loadScene(std::string(SMOKEVIS_SOURCE_DIR) + "/scenes/cornell-box/scene.json");
  EXPECT_EQ(s.name, "cornell-box");
  // light 1 + floor 1 + ceiling 4 (around the light) + 3 walls + 2 blocks x 5 quads = 19 quads
  EXPECT_EQ(s.mesh.triangles.size(), 38u);
  ASSERT_EQ(s.lights.size(), 1u);
  const Light& l = s.lights[0];
  EXPECT_EQ(l.kind, LightKind::Area);
  EXPECT_EQ(l.name, "light");
  EXPECT_NEAR(l.area, 0.105 * 0.130, 1e-7);
  EXPECT_EQ(l.tri_count, 2u);
  for (uint32_t t = l.tri_begin; t < l.tri_begin + l.tri_count; ++t) {
    EXPECT_EQ(s.mesh.light[t], 0);
    EXPECT_LT(s.mesh.geometricNormal(t).y, 0);  // emits downwards
  }
  int emissive = 0;
  for (int32_t x : s.mesh.light) emissive += x >= 0;
  EXPECT_EQ(emissive, 2);
  // Stated absolute scale: 400 lm, one-sided Lambertian: L_v = Phi / (pi A) = 9328 cd/m^2.
  EXPECT_NEAR(photometric(l.spectrum) * kPiD * l.area, 400, 400 * 1e-5);
  EXPECT_NEAR(photometric(l.spectrum), 400 / (kPiD * 0.01365), 1);
  // The measured light spectrum is 0 at 400 nm and rises to 18.4 at 700 nm.
  EXPECT_LT(l.spectrum[2], l.spectrum[32]);
  // Ceiling pieces + light = the published ceiling (556 x 559.2 mm).
  double ceiling = 0;
  for (size_t t = 0; t < s.mesh.triangles.size(); ++t)
    if (s.object_names[s.mesh.object[t]].rfind("ceiling", 0) == 0) ceiling += s.mesh.area(uint32_t(t));
  EXPECT_NEAR(ceiling + l.area, 0.556 * 0.5592, 1e-6);
  // Camera from the published data.
  EXPECT_NEAR(s.camera.position.x, 0.278, 1e-6);
  EXPECT_NEAR(s.camera.position.y, 0.273, 1e-6);
  EXPECT_NEAR(s.camera.position.z, -0.8, 1e-6);
  EXPECT_NEAR(s.camera.vfov_degrees, 39.3, 1e-5);
  EXPECT_EQ(s.camera.width, 256);
  EXPECT_EQ(s.camera.height, 256);
  // Measured reflectances: green wall greener than red in the middle of the spectrum, all in [0,1].
  ASSERT_EQ(s.materials.size(), 4u);
  for (const Material& m : s.materials) {
    EXPECT_GE(m.reflectance.minValue(), 0);
    EXPECT_LE(m.reflectance.maxValue(), 1);
  }
  const Bounds3 b = s.bounds();
  EXPECT_NEAR(b.hi.x, 0.556, 1e-6);
  EXPECT_NEAR(b.hi.y, 0.5488, 1e-6);
}

// The full example in docs/scene-format.md must load (assets replaced by small stand-ins).
TEST(SceneLoader, DocumentationExampleLoads) {
  std::ifstream in(std::string(SMOKEVIS_SOURCE_DIR) + "/docs/scene-format.md");
  ASSERT_TRUE(in);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  const size_t sec = doc.find("## Full example");
  ASSERT_NE(sec, std::string::npos);
  const size_t a = doc.find("```json\n", sec) + 8, b = doc.find("```", a);
  ASSERT_LT(a, b);
  const std::string dir = testing::TempDir() + "/doc_example";
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/paint.csv") << "nm,white\n380,0.8\n780,0.85\n";
  std::ofstream(dir + "/corridor_walls.obj") << "v 0 0 0\nv 0 0 10000\nv 0 2700 10000\nv 0 2700 0\nf 1 2 3 4\n";
  std::ofstream(dir + "/rail.obj") << "v 0 0 0\nv 1 0 0\nv 1 0.05 0\nf 1 2 3\n";
  std::filesystem::copy_file(std::string(SMOKEVIS_SOURCE_DIR) + "/tests/data/ies/asymmetric.ies", dir + "/downlight.ies",
                             std::filesystem::copy_options::overwrite_existing);
  Scene s = loadSceneFromString(doc.substr(a, b - a), dir, "example.json");
  EXPECT_EQ(s.name, "corridor-demo");
  EXPECT_EQ(s.object_names.size(), 5u);
  ASSERT_EQ(s.lights.size(), 6u);  // exit sign, ceiling panel, 2 spots, point, sun
  EXPECT_EQ(s.lights[0].name, "exit_sign");
  EXPECT_LT(s.mesh.geometricNormal(s.lights[0].tri_begin).z, 0);  // faces the camera
  EXPECT_LT(s.mesh.geometricNormal(s.lights[1].tri_begin).y, 0);  // ceiling panel faces down
  EXPECT_NEAR(photometric(s.lights[0].spectrum), 200, 1e-3);
  EXPECT_NEAR(photometric(s.lights[1].spectrum) * kPiD * s.lights[1].area, 3000, 3000 * 1e-5);
  EXPECT_NEAR(s.lights[1].area, 0.36, 1e-6);
  EXPECT_NEAR(photometric(s.lights[5].spectrum), 80000, 80000 * 1e-5);
  EXPECT_NEAR(s.camera.position.z, 0.5, 1e-6);
}

// --- malformed inputs: each names the file, the JSON path and what is expected -----------------

TEST(SceneLoaderErrors, InvalidJson) { expectError("{\"format\": \"smokevis-scene/1\",", "", "invalid JSON"); }

TEST(SceneLoaderErrors, DuplicateKey) {
  expectError(R"({"format": "smokevis-scene/1", "materials": {"a": {"reflectance": {"constant": 0.5}}},
      "objects": [{"type": "quad", "material": "a", "vertices": [[0,0,0],[1,0,0],[1,1,0],[0,1,0]]},
                  {"type": "quad", "material": "a", "material": "b", "vertices": []}]})",
              "/objects/1/material", "duplicate key");
  expectError(R"({"format": "smokevis-scene/1", "format": "smokevis-scene/1"})", "/format", "duplicate key");
}

TEST(SceneLoaderErrors, MissingAndWrongFormat) {
  json j = baseScene();
  j.erase("format");
  expectErrorJ(j, "/format", "missing required section");
  j["format"] = "smokevis-scene/2";
  expectErrorJ(j, "/format", "\"smokevis-scene/1\"");
  j["format"] = 1;
  expectErrorJ(j, "/format", "expected a string, got a number");
}

TEST(SceneLoaderErrors, UnknownTopLevelSection) {
  json j = baseScene();
  j["signs"] = json::array();
  expectErrorJ(j, "/signs", "unknown top-level section; allowed: format, name, description, units");
}

TEST(SceneLoaderErrors, UnknownFieldInObject) {
  json j = baseScene();
  j["objects"][0]["colour"] = "red";
  expectErrorJ(j, "/objects/0/colour", "unknown field; allowed here: type, name, material, transform, emission, vertices");
}

TEST(SceneLoaderErrors, WrongType) {
  json j = baseScene();
  j["camera"]["vfov"] = "wide";
  expectErrorJ(j, "/camera/vfov", "expected a number, got a string");
  j = baseScene();
  j["objects"] = json::object();
  expectErrorJ(j, "/objects", "expected an array of objects, got an object");
}

TEST(SceneLoaderErrors, MissingFiles) {
  json j = baseScene();
  j["objects"][0] = json::parse(R"({"type": "obj", "file": "nope.obj", "material": "grey"})");
  expectErrorJ(j, "/objects/0/file", "file 'nope.obj' not found");
  j = baseScene();
  j["spectra"] = json::parse(R"({"x": {"csv": "missing.csv", "column": "a"}})");
  expectErrorJ(j, "/spectra/x/csv", "file 'missing.csv' not found");
  j = baseScene();
  j["lights"] = json::parse(R"([{"type": "spot", "position": [0,1,0], "direction": [0,-1,0], "ies": "gone.ies", "spectrum": {"constant": 1}}])");
  expectErrorJ(j, "/lights/0/ies", "file 'gone.ies' not found");
}

TEST(SceneLoader, CsvWithOneValueColumnNeedsNoColumnName) {
  json j = baseScene();
  j["spectra"] = json::parse(R"({"led": {"csv": "../../../scenes/cornell-box/light_emission.csv"}})");
  j["objects"][0]["emission"] = json::parse(R"({"luminance": 100, "spectrum": "led"})");
  Scene s = load(j);
  EXPECT_NEAR(photometric(s.lights[0].spectrum), 100, 1e-3);
  EXPECT_EQ(s.lights[0].spectrum[0], 0.0f);  // the measured light spectrum is 0 below 400 nm
  j["spectra"] = json::parse(R"({"x": {"csv": "spectra.csv"}})");
  expectErrorJ(j, "/spectra/x/csv", "2 value columns (flat, ramp): name one with \"column\"");
}

TEST(SceneLoaderErrors, CsvColumnMissingNamesBothFiles) {
  json j = baseScene();
  j["spectra"] = json::parse(R"({"x": {"csv": "spectra.csv", "column": "blue"}})");
  expectErrorJ(j, "/spectra/x/csv", "spectra.csv: column 'blue': no such column; the file has: flat, ramp");
}

TEST(SceneLoaderErrors, NonFiniteNumber) {
  // JSON has no NaN/Inf literals; an overflowing literal is the way they sneak in. The parser refuses
  // it before any path is known (the message quotes the literal); numbers put in by code are checked
  // at their path (number()).
  std::string text = baseScene().dump();
  const std::string key = "\"vfov\":40";
  ASSERT_NE(text.find(key), std::string::npos);
  text.replace(text.find(key), key.size(), "\"vfov\":1e999");
  expectError(text, "", "invalid JSON: number overflow parsing '1e999'");
}

TEST(SceneLoaderErrors, ReflectanceOutOfRange) {
  json j = baseScene();
  j["materials"]["grey"]["reflectance"] = {{"constant", 1.2}};
  expectErrorJ(j, "/materials/grey/reflectance", "reflectance must be within [0, 1]");
  j["materials"]["grey"]["reflectance"] = {{"rgb", {0.5, 1.5, 0.5}}};
  expectErrorJ(j, "/materials/grey/reflectance/rgb/1", "rgb components must be in [0, 1]");
  j["materials"]["grey"]["reflectance"] = {{"constant", -0.1}};
  expectErrorJ(j, "/materials/grey/reflectance", "spectrum must be >= 0");
}

TEST(SceneLoaderErrors, NegativeLuminanceAndFlux) {
  json j = baseScene();
  j["objects"][0]["emission"] = json::parse(R"({"luminance": -5, "spectrum": {"illuminant": "D65"}})");
  expectErrorJ(j, "/objects/0/emission/luminance", "luminance (cd/m^2) must be > 0, got -5");
  j["objects"][0]["emission"] = json::parse(R"({"flux": 0, "spectrum": {"illuminant": "D65"}})");
  expectErrorJ(j, "/objects/0/emission/flux", "must be > 0");
  j["objects"][0]["emission"] = json::parse(R"({"flux": 10, "luminance": 5, "spectrum": {"illuminant": "D65"}})");
  expectErrorJ(j, "/objects/0/emission", "at most one of");
  j["objects"][0]["emission"] = json::parse(R"({"luminance": 5, "spectrum": {"rgb": [1, 0, 0]}})");
  expectErrorJ(j, "/objects/0/emission/spectrum/rgb", "reflectances only");
  j["objects"][0]["emission"] = json::parse(R"({"luminance": 5, "spectrum": {"constant": 0}})");
  expectErrorJ(j, "/objects/0/emission/spectrum", "no visible power");
}

TEST(SceneLoaderErrors, ZeroAreaAndFoldedQuads) {
  json j = baseScene();
  j["objects"][0]["vertices"] = json::parse("[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]");
  expectErrorJ(j, "/objects/0/vertices", "quad has zero area");
  j["objects"][0]["vertices"] = json::parse("[[0,0,0],[1,0,0],[0,1,0],[1,1,0]]");
  expectErrorJ(j, "/objects/0/vertices", "folds over itself");
  j["objects"][0]["vertices"] = json::parse("[[0,0,0],[1,0,0],[0,1,0]]");
  expectErrorJ(j, "/objects/0/vertices", "expected 4 vertices");
}

TEST(SceneLoaderErrors, DegenerateCamera) {
  json j = baseScene();
  j["camera"]["look_at"] = j["camera"]["position"];
  expectErrorJ(j, "/camera/look_at", "look_at must differ from position");
  j = baseScene();
  j["camera"]["up"] = {0, 0, -2};
  expectErrorJ(j, "/camera/up", "up must not be parallel to the view direction");
  j = baseScene();
  j["camera"]["vfov"] = 180;
  expectErrorJ(j, "/camera/vfov", "(0, 180)");
  j = baseScene();
  j["camera"]["width"] = 0;
  expectErrorJ(j, "/camera/width", "expected an integer in [1, 65536]");
  j["camera"]["width"] = 12.5;
  expectErrorJ(j, "/camera/width", "expected an integer, got a number with a fraction");
  j["camera"]["width"] = 65536;
  j["camera"]["height"] = 65536;
  expectErrorJ(j, "/camera/width", "at most 67108864 pixels");
}

TEST(SceneLoaderErrors, UnknownMaterialNamesPath) {
  json j = baseScene();
  for (int i = 0; i < 3; ++i) j["objects"].push_back(j["objects"][0]);
  j["objects"][3]["material"] = "gray";
  expectErrorJ(j, "/objects/3/material", "unknown material 'gray'; defined in /materials: grey");
}

TEST(SceneLoaderErrors, ObjMaterialNotInScene) {
  json j = baseScene();
  j["objects"][0] = json::parse(R"({"type": "obj", "file": "unknown_material.obj"})");
  j["materials"] = json::parse(R"({"white": {"reflectance": {"constant": 0.8}}})");
  expectErrorJ(j, "/objects/0/file", "uses material 'grey', which is not defined in /materials");
  j["objects"][0] = json::parse(R"({"type": "obj", "file": "plain.obj"})");
  expectErrorJ(j, "/objects/0/material", "give a default \"material\"");
}

TEST(SceneLoaderErrors, TrianglesIndices) {
  json j = baseScene();
  j["objects"][0] = json::parse(R"({"type": "triangles", "material": "grey", "vertices": [[0,0,0],[1,0,0],[0,1,0]], "indices": [0,1,2, 0,1,3]})");
  expectErrorJ(j, "/objects/0/indices/5", "expected an integer in [0, 2], got 3");
  j["objects"][0]["indices"] = {0, 1};
  expectErrorJ(j, "/objects/0/indices", "3 per triangle");
  j["objects"][0]["indices"] = {0, 1, 1};
  expectErrorJ(j, "/objects/0/indices/0", "triangle 0 has zero area");
}

TEST(SceneLoaderErrors, UnitsAndTransforms) {
  json j = baseScene();
  j["units"] = "cm";
  expectErrorJ(j, "/units", "expected \"m\" or \"mm\"");
  j = baseScene();
  j["objects"][0]["transform"] = {{"scale", 0}};
  expectErrorJ(j, "/objects/0/transform/scale", "non-zero");
  j["objects"][0]["transform"] = json::parse(R"({"matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1,1]]})");
  expectErrorJ(j, "/objects/0/transform/matrix/3", "last row must be [0, 0, 0, 1]");
  j["objects"][0]["transform"] = json::parse(R"({"rotate": {"axis": [0,0,0], "degrees": 10}})");
  expectErrorJ(j, "/objects/0/transform/rotate/axis", "non-zero direction");
  j["objects"][0]["transform"] = json::parse(R"({"matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "translate": [1,2,3]})");
  expectErrorJ(j, "/objects/0/transform/matrix", "cannot be combined");
}

TEST(SceneLoaderErrors, Lights) {
  json j = baseScene();
  j["lights"] = json::parse(R"([{"type": "lamp"}])");
  expectErrorJ(j, "/lights/0/type", "unknown light type 'lamp'");
  j["lights"] = json::parse(R"([{"type": "point", "position": [0,1,0], "intensity": -3, "spectrum": {"constant": 1}}])");
  expectErrorJ(j, "/lights/0/intensity", "intensity (cd) must be > 0");
  j["lights"] = json::parse(R"([{"type": "point", "position": [0,1,0], "intensity": 3}])");
  expectErrorJ(j, "/lights/0/spectrum", "missing required field");
  j["lights"] = json::parse(R"([{"type": "spot", "position": [0,1,0], "aim": [0,0,0], "direction": [0,-1,0], "intensity": 3, "cone": {"inner": 10, "outer": 20}, "spectrum": {"constant": 1}}])");
  expectErrorJ(j, "/lights/0/aim", "exactly one of \"aim\"");
  j["lights"] = json::parse(R"([{"type": "spot", "position": [0,1,0], "aim": [0,1,0], "intensity": 3, "cone": {"inner": 10, "outer": 20}, "spectrum": {"constant": 1}}])");
  expectErrorJ(j, "/lights/0/aim", "coincides");
  j["lights"] = json::parse(R"([{"type": "spot", "position": [0,1,0], "aim": [0,0,0], "intensity": 3, "cone": {"inner": 30, "outer": 20}, "spectrum": {"constant": 1}}])");
  expectErrorJ(j, "/lights/0/cone/inner", "[0, outer]");
  j["lights"] = json::parse(R"([{"type": "sun", "direction": [0,-1,0], "illuminance": 1e5, "spectrum": "daylight"}])");
  expectErrorJ(j, "/lights/0/spectrum", "unknown spectrum 'daylight'");
  j["lights"] = json::parse(R"([{"type": "sun", "direction": [0,0,0], "illuminance": 1e5, "spectrum": {"illuminant": "D50"}}])");
  expectErrorJ(j, "/lights/0/direction", "non-zero direction");
}

TEST(SceneLoaderErrors, IesErrorsCarryTheJsonPathAndIesField) {
  json j = baseScene();
  j["lights"] = json::parse(R"([{"type": "spot", "position": [0,1,0], "direction": [0,-1,0], "ies": "../scenes/spectra.csv", "spectrum": {"constant": 1}}])");
  expectErrorJ(j, "/lights/0/ies", "TILT: no TILT= line found");
}

TEST(SceneLoaderErrors, SpectrumSpecErrors) {
  json j = baseScene();
  j["materials"]["grey"]["reflectance"] = json::parse(R"({"constant": 0.5, "rgb": [1,1,1]})");
  expectErrorJ(j, "/materials/grey/reflectance", "give exactly one of");
  j["materials"]["grey"]["reflectance"] = json::parse(R"({"table": {"nm": [500, 400], "values": [0.1, 0.2]}})");
  expectErrorJ(j, "/materials/grey/reflectance/table/nm/1", "increase strictly");
  j["materials"]["grey"]["reflectance"] = json::parse(R"({"table": {"nm": [400, 500], "values": [0.1]}})");
  expectErrorJ(j, "/materials/grey/reflectance/table/values", "as many values");
  j["materials"]["grey"]["reflectance"] = json::parse(R"({"blackbody": -1})");
  expectErrorJ(j, "/materials/grey/reflectance/blackbody", "temperature");
  j["materials"]["grey"]["reflectance"] = json::parse(R"({"constant": 0.5, "column": "x"})");
  expectErrorJ(j, "/materials/grey/reflectance/column", "unknown field");
  j = baseScene();
  j["spectra"] = json::parse(R"({"a": {"constant": 0.5}, "b": "a"})");
  expectErrorJ(j, "/spectra/b", "must be defined directly");
}

TEST(SceneLoaderErrors, MediaGoesToTheMediaLoader) {
  json j = baseScene();
  j["media"] = json::object();
  expectErrorJ(j, "/media", "expected an array of media");
}

// The bundled FDS scene: its medium is the smoke of data/fds/corridor converted by
// `smokevis fds2vdb` (scenes/fds-corridor/smoke), and the whole chain .q -> .vdb -> scene medium
// reproduces FDS's own instantaneous devices EXTi_* (cell values at the device point, written on
// the dump's time step) within 5 % once the smoke is mixed (t >= 30 s), as the importer must
// (issue 6). Earlier dumps (front passing) are printed, not required.
TEST(SceneLoader, FdsCorridorSmokeMatchesFdsDevices) {
  const Scene s = loadScene(std::string(SMOKEVIS_SOURCE_DIR) + "/scenes/fds-corridor/scene.json");
  EXPECT_EQ(s.name, "fds-corridor");
  ASSERT_EQ(s.lights.size(), 4u);  // three luminaires + the internally lit exit sign
  for (const char* o : {"exit_sign", "wall_sign", "floor"})
    EXPECT_NE(std::find(s.object_names.begin(), s.object_names.end(), o), s.object_names.end()) << o;
  ASSERT_EQ(s.media.size(), 1u);
  const Medium& m = *s.media[0];
  ASSERT_EQ(m.keyframes().size(), 6u);  // the six PLOT3D dumps, 10.03 ... 120.00 s
  // Flat over wavelength: the classic and rendered metrics see the same K.
  EXPECT_FLOAT_EQ(m.extinctionShape()[0], m.extinctionShape()[40]);

  const auto d = fds_test::readDevc(std::string(SMOKEVIS_DATA_DIR) + "/fds/corridor/corridor_devc.csv");
  const std::vector<std::pair<std::string, Vec3>> devices = {
      {"EXTi_x2", {2.1f, 1.1f, 1.9f}}, {"EXTi_x6", {6.1f, 1.1f, 1.9f}}, {"EXTi_x9.5", {9.5f, 1.1f, 1.9f}}};
  int checked = 0;
  for (const MediumKeyframe& kf : m.keyframes()) {
    const auto row = std::min_element(d.rows.begin(), d.rows.end(), [&](const auto& a, const auto& b) {
      return std::abs(a[0] - kf.time) < std::abs(b[0] - kf.time);
    });
    ASSERT_LT(std::abs((*row)[0] - kf.time), 0.01) << "a device row on the dump's time step";
    for (const auto& [name, p] : devices) {
      const int col = d.col(name);
      ASSERT_GE(col, 0) << name;
      const double dev = (*row)[size_t(col)];
      const double k = m.referenceExtinction(p, kf.time);
      std::printf("  t = %7.2f s  %-10s FDS K = %7.4f /m  scene medium K = %7.4f /m", kf.time, name.c_str(), dev, k);
      if (dev > 0.01) std::printf("  (%+.2f %%)", 100 * (k - dev) / dev);  // no percentage of clear air
      std::printf("\n");
      if (kf.time >= 30) {
        EXPECT_NEAR(k, dev, 0.05 * dev) << name << " at t = " << kf.time;
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 12);
}

TEST(SceneLoaderErrors, CoordinatesAndLightAmountsBeyondAnyBuildingAreRefused) {
  // Beyond 1e7 m Embree's ray setup aborts the process; beyond 1e12 cd a light's terms overflow.
  json j = baseScene();
  j["camera"]["position"] = json::parse("[18446744073709551617, 0.5, 2]");
  expectErrorJ(j, "/camera/position/0", "coordinate beyond 1e7 m");
  j = baseScene();
  j["objects"][0]["vertices"][1] = json::parse("[2e7, 0, 0]");
  expectErrorJ(j, "/objects/0", "beyond 1e7 m");
  j = baseScene();
  j["lights"] = json::parse(R"([{"type": "point", "position": [0.5, 0.5, 1], "flux": 1e308, "spectrum": {"blackbody": 3000}}])");
  expectErrorJ(j, "/lights/0", "beyond 1e12");
  j["lights"][0]["flux"] = 1e6;  // a bright but real lamp
  EXPECT_NO_THROW(load(j));
  j["lights"] = json::parse(R"([{"type": "sun", "direction": [0, -1, 0], "illuminance": 1e30, "spectrum": {"blackbody": 5800}}])");
  expectErrorJ(j, "/lights/0/illuminance", "beyond 1e12 lx");
}
