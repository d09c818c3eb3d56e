// Which files a scene upload carries, and the daemon's refusal of references outside the upload.
#include "study/scene_assets.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "core/error.h"

using namespace smokevis;
namespace fs = std::filesystem;

TEST(SceneAssets, CollectsReferencedFilesOnly) {
  const fs::path d = fs::temp_directory_path() / ("smokevis_assets_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d / "meshes");
  std::ofstream(d / "refl.csv") << "nm,white\n400,0.5\n";
  std::ofstream(d / "meshes" / "a.obj") << "v 0 0 0\n";
  std::ofstream(d / "unrelated.txt") << "x";
  std::ofstream(d / "scene.json") << R"({"format": "smokevis-scene/1", "name": "refl.csv",
    "spectra": {"w": {"csv": "refl.csv", "column": "white"}}, "objects": [{"type": "obj", "file": "meshes/a.obj"},
    {"type": "obj", "file": "./meshes/a.obj"}]})";
  const auto files = collectSceneFiles((d / "scene.json").string());
  ASSERT_EQ(files.size(), 3u);
  EXPECT_EQ(files[0].rel_path, "scene.json");
  std::map<std::string, SceneFile> by;
  for (const auto& f : files) by[f.rel_path] = f;
  ASSERT_TRUE(by.count("refl.csv"));
  ASSERT_TRUE(by.count("meshes/a.obj"));  // "./meshes/a.obj" is the same file, listed once
  EXPECT_EQ(by["refl.csv"].size, 17u);
  EXPECT_EQ(by["refl.csv"].sha256.size(), 64u);
  // A reference outside the scene's directory cannot be uploaded.
  std::ofstream(d / "meshes" / "b.json") << R"({"spectra": {"w": {"csv": "../refl.csv"}}})";
  try {
    collectSceneFiles((d / "meshes" / "b.json").string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "/spectra/w/csv");
  }
  fs::remove_all(d);
}

TEST(SceneAssets, AnObjsMaterialLibrariesAreUploadedWithIt) {
  // The daemon refused such a scene that loads locally: box.mtl, named inside box.obj, stayed behind.
  const fs::path d = fs::temp_directory_path() / ("smokevis_assets_mtl_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d / "meshes");
  std::ofstream(d / "meshes" / "box.obj") << "mtllib box.mtl\nmtllib missing.mtl\nv 0 0 0\n";
  std::ofstream(d / "meshes" / "box.mtl") << "newmtl m\nKd 0.5 0.5 0.5\n";
  std::ofstream(d / "scene.json") << R"({"format": "smokevis-scene/1", "objects": [{"type": "obj", "file": "meshes/box.obj"}]})";
  const auto files = collectSceneFiles((d / "scene.json").string());
  std::map<std::string, SceneFile> by;
  for (const auto& f : files) by[f.rel_path] = f;
  EXPECT_EQ(files.size(), 3u);
  EXPECT_TRUE(by.count("meshes/box.mtl"));  // a missing one is the loader's error to report, not the upload's
  std::ofstream(d / "meshes" / "box.obj") << "mtllib ../../outside.mtl\nv 0 0 0\n";
  try {
    collectSceneFiles((d / "scene.json").string());
    FAIL() << "an mtllib outside the scene's directory was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "mtllib");
  }
  fs::remove_all(d);
}

TEST(SceneAssets, EscapesRefused) {
  using nlohmann::json;
  EXPECT_NO_THROW(checkNoPathEscapes(json::parse(R"({"a": "x.csv", "description": "see /etc or ../docs"})"), "s"));
  for (const char* bad : {R"({"a": {"csv": "/etc/passwd"}})", R"({"o": [{"file": "../../x.obj"}]})",
                          R"({"o": [{"file": "m/../../x.obj"}]})"}) {
    EXPECT_THROW(checkNoPathEscapes(json::parse(bad), "s"), InputError) << bad;
  }
}

TEST(SceneAssets, DigestIndependentOfOrder) {
  EXPECT_EQ(sceneDigest({{"a", "1"}, {"b", "2"}}), sceneDigest({{"b", "2"}, {"a", "1"}}));
  EXPECT_NE(sceneDigest({{"a", "1"}, {"b", "2"}}), sceneDigest({{"a", "2"}, {"b", "1"}}));
}
