#pragma once
// The files a scene JSON references (CSV spectra, OBJ meshes, IES profiles, VDB grids): what the
// client uploads with a scene, and what the daemon checks so that an uploaded scene can only read
// its own files. A reference is any string value of the JSON that names a file relative to the
// scene's directory.
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace smokevis {

struct SceneFile {
  std::string rel_path;  // '/'-separated, relative to the scene's directory
  std::string abs_path;
  uint64_t size = 0;
  std::string sha256;
};

// The scene JSON itself (first) and every existing file its string values name, relative to the
// scene's directory. Throws InputError (naming the JSON path) for a reference that is absolute or
// leaves the directory ("../x.csv"): such a scene cannot be uploaded as is.
std::vector<SceneFile> collectSceneFiles(const std::string& scene_path);

// Throws InputError naming the JSON path of the first string value that is an absolute path or
// contains a ".." component (the daemon refuses them in uploaded scenes).
void checkNoPathEscapes(const nlohmann::json& scene, const std::string& file);

// Content digest of a set of files: sha256 over "rel_path\0sha256\n" in rel_path order.
std::string sceneDigest(std::vector<std::pair<std::string, std::string>> path_and_sha);

}  // namespace smokevis
