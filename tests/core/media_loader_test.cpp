#include "core/media_loader.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/media.h"
#include "core/smoke_layer.h"
#include "tests/core/media_test_util.h"

using namespace smokevis;

namespace {
std::string loadError(const std::string& text, const std::string& base = "") {
  Scene s;
  try {
    loadMediaSection(nlohmann::json::parse(text), "scene.json", base, s);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(MediaLoader, HomogeneousBoxWithSpectralProperties) {
  Scene s;
  loadMediaSection(nlohmann::json::parse(R"([{"name": "fog", "bounds": {"min": [0,0,0], "max": [1,2,3]},
      "soot_density": 1e-4, "mass_extinction": 10000, "spectral_exponent": 1, "reference_wavelength": 550,
      "albedo": {"constant": 0.5}, "g": 0.3, "emission": {"temperature": 1200}}])"),
                   "scene.json", "", s);
  ASSERT_EQ(s.media.size(), 1u);
  const Medium& m = *s.media[0];
  EXPECT_NEAR(m.referenceExtinction({0.5f, 1, 1}, 0), 1.0f, 1e-5);
  EXPECT_NEAR(m.extinctionShape()[17], 1.0f, 1e-5);  // 550 nm
  EXPECT_FLOAT_EQ(m.g(), 0.3f);
  EXPECT_FLOAT_EQ(m.albedo()[3], 0.5f);
  EXPECT_TRUE(m.hasEmission());
}

TEST(MediaLoader, KeyframesFromSmokeLayerFiles) {
  const std::string dir = smokevis::testing::tempDir("media_loader_kf");
  SmokeLayerParams p;
  p.corridor_max = Vec3(2, 2.5f, 6);
  p.voxel = 0.25f;
  const auto files = writeSmokeKeyframes(p, {0, 60}, {0.5f, 1.0f}, dir);
  Scene s;
  loadMediaSection(nlohmann::json::parse(R"([{"name": "smoke", "keyframes": [
      {"time": 60, "vdb": "smoke_1.vdb"}, {"time": 0, "vdb": "smoke_0.vdb", "grid": "extinction"}]}])"),
                   "scene.json", dir, s);
  const Medium& m = *s.media[0];
  ASSERT_EQ(m.keyframes().size(), 2u);
  // 0.75 m below the ceiling: outside the 0.5 m layer at t=0, inside the 1.0 m layer at t=60.
  const Vec3 x{1, 1.75f, 3};
  EXPECT_LT(m.referenceExtinction(x, 0), 0.05f);
  EXPECT_GT(m.referenceExtinction(x, 60), 0.3f);
  const float mid = m.referenceExtinction(x, 30);
  EXPECT_NEAR(mid, 0.5f * (m.referenceExtinction(x, 0) + m.referenceExtinction(x, 60)), 1e-4);
  EXPECT_FLOAT_EQ(m.referenceExtinction({1, 0.2f, 3}, 60), 0.0f);  // clear air below the layer
}

// Half floats hold at most 65504 and lose precision below 6.1e-5: a very dense layer and soot
// densities (extinction / 8700) are written so that they read back as written.
TEST(MediaLoader, SmokeLayerFilesHoldDenseLayersAndSootDensities) {
  for (const bool soot : {false, true}) {
    const std::string dir = smokevis::testing::tempDir(soot ? "media_loader_soot" : "media_loader_dense");
    SmokeLayerParams p;
    p.corridor_max = Vec3(2, 2.5f, 6);
    p.voxel = 0.25f;
    p.sigma_layer = soot ? 0.5f : 60000.0f;
    p.soot_density = soot;
    writeSmokeKeyframes(p, {0}, {1.0f}, dir);
    Scene s;
    const auto section = nlohmann::json::parse(std::string(R"([{"name": "smoke", )") +
                                               (soot ? R"("quantity": "soot_density", )" : "") +
                                               R"("keyframes": [{"time": 0, "vdb": "smoke_0.vdb", "grid": ")" +
                                               (soot ? "soot_density" : "extinction") + R"("}]}])");
    if (!soot) {
      // 6e4 1/m (beyond a half float) is written without overflow, and then refused by the medium,
      // which accepts at most Medium::kMaxExtinction, naming the file and the grid.
      try {
        loadMediaSection(section, "scene.json", dir, s);
        ADD_FAILURE() << "6e4 1/m accepted";
      } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("smoke_0.vdb: grid 'extinction': extinction up to "), std::string::npos)
            << e.what();
        EXPECT_NE(std::string(e.what()).find("at most 10000 1/m"), std::string::npos) << e.what();
      }
      continue;
    }
    loadMediaSection(section, "scene.json", dir, s);
    const Medium& m = *s.media[0];
    // Inside the layer, well above the interface: the layer's extinction (the soot density times
    // FDS's 8700 m^2/kg), to the grid's own float precision.
    const float k = m.referenceExtinction({1, 2.3f, 3}, 0);
    EXPECT_TRUE(std::isfinite(k)) << soot;
    EXPECT_GT(k, 0.5f * p.sigma_layer) << soot;
    EXPECT_LT(k, 2.0f * p.sigma_layer) << soot;
  }
}

TEST(MediaLoader, RejectsBadInputAtItsPath) {
  EXPECT_NE(loadError(R"([{"extinction": 1}])").find("/media/0/bounds"), std::string::npos);
  EXPECT_NE(loadError(R"([{"bounds": {"min": [0,0,0], "max": [1,1,1]}, "extinction": -1}])").find("/media/0/extinction"),
            std::string::npos);
  EXPECT_NE(loadError(R"([{"bounds": {"min": [0,0,0], "max": [1,1,1]}, "extinction": 1, "colour": 2}])").find("unknown field"),
            std::string::npos);
  EXPECT_NE(loadError(R"([{"bounds": {"min": [0,0,0], "max": [1,1,1]}, "extinction": 1, "albedo": 1.5}])").find("/media/0/albedo"),
            std::string::npos);
  EXPECT_NE(loadError(R"([{"bounds": {"min": [0,0,0], "max": [1,1,1]}, "extinction": 1, "g": 1}])").find("/media/0/g"),
            std::string::npos);
  const std::string e = loadError(R"([{"keyframes": [{"time": 0, "vdb": "missing.vdb"}]}])", "/nonexistent");
  EXPECT_NE(e.find("/media/0/keyframes/0"), std::string::npos) << e;
  EXPECT_NE(e.find("missing.vdb"), std::string::npos) << e;
  EXPECT_NE(e.find("'extinction'"), std::string::npos) << e;
  EXPECT_NE(loadError(R"([{"mesh": "nothing", "extinction": 1}])").find("no object named 'nothing'"), std::string::npos);
}
