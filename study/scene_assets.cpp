#include "study/scene_assets.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <cctype>
#include <functional>
#include <set>

#include "core/digest.h"
#include "core/error.h"

namespace smokevis {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

bool looksEscaping(const std::string& s) {
  if (s.empty()) return false;
  if (s[0] == '/' || s[0] == '\\' || s[0] == '~') return true;
  for (const auto& part : fs::path(s))
    if (part == "..") return true;
  return false;
}

void walk(const json& j, const std::string& path, const std::function<void(const std::string&, const std::string&)>& f) {
  if (j.is_string()) {
    f(j.get<std::string>(), path);
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) walk(it.value(), path + "/" + it.key(), f);
  } else if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i) walk(j[i], path + "/" + std::to_string(i), f);
  }
}

// Free text that is not a file reference.
bool isProse(const std::string& path) {
  const auto slash = path.rfind('/');
  const std::string key = path.substr(slash + 1);
  return key == "description" || key == "name" || key == "comment" || key == "notes";
}

}  // namespace

void checkNoPathEscapes(const json& scene, const std::string& file) {
  walk(scene, "", [&](const std::string& s, const std::string& p) {
    if (!isProse(p) && looksEscaping(s))
      throw InputError(file, p, "'" + s + "' is an absolute path or leaves the scene's directory; an uploaded "
                                      "scene may only reference files uploaded with it");
  });
}

std::vector<SceneFile> collectSceneFiles(const std::string& scene_path) {
  std::ifstream in(scene_path);
  if (!in) throw InputError(scene_path, "", "cannot open the scene file");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw InputError(scene_path, "", std::string("not valid JSON: ") + e.what());
  }
  const fs::path dir = fs::absolute(scene_path).parent_path();
  std::vector<SceneFile> files;
  SceneFile self;
  self.rel_path = fs::path(scene_path).filename().string();
  self.abs_path = fs::absolute(scene_path).string();
  files.push_back(self);
  std::set<std::string> seen{self.rel_path};
  walk(j, "", [&](const std::string& s, const std::string& p) {
    if (s.empty() || isProse(p) || s.size() > 1024) return;
    std::error_code ec;
    const fs::path cand = fs::path(s).is_absolute() ? fs::path(s) : dir / s;
    if (!fs::is_regular_file(cand, ec)) return;
    if (looksEscaping(s))
      throw InputError(scene_path, p, "'" + s + "' lies outside the scene's directory; to upload the scene, copy "
                                          "the file beside (or below) the scene JSON and reference it relatively");
    const std::string rel = fs::path(s).lexically_normal().generic_string();
    if (seen.insert(rel).second) files.push_back({rel, cand.string(), 0, ""});
  });
  // An OBJ names its materials' files itself ("mtllib a.mtl", relative to the OBJ's folder): they
  // are part of the scene too, or the daemon's copy of an OBJ scene loses its materials' file.
  for (size_t i = 0, n = files.size(); i < n; ++i) {
    std::string ext = fs::path(files[i].rel_path).extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (ext != ".obj") continue;
    std::ifstream obj(files[i].abs_path);
    for (std::string line; std::getline(obj, line);) {
      if (line.rfind("mtllib", 0) != 0 || line.size() < 7 || !std::isspace(static_cast<unsigned char>(line[6]))) continue;
      std::istringstream names(line.substr(7));
      for (std::string name; names >> name;) {
        const std::string rel = (fs::path(files[i].rel_path).parent_path() / name).lexically_normal().generic_string();
        if (looksEscaping(rel))
          throw InputError(files[i].abs_path, "mtllib", "'" + name + "' lies outside the scene's directory");
        const fs::path cand = fs::path(files[i].abs_path).parent_path() / name;
        std::error_code ec;
        if (fs::is_regular_file(cand, ec) && seen.insert(rel).second) files.push_back({rel, cand.string(), 0, ""});
      }
    }
  }
  for (auto& f : files) {
    f.size = fs::file_size(f.abs_path);
    f.sha256 = sha256File(f.abs_path);
  }
  return files;
}

std::string sceneDigest(std::vector<std::pair<std::string, std::string>> v) {
  std::sort(v.begin(), v.end());
  Sha256 h;
  for (const auto& [p, s] : v) {
    h.update(p);
    h.update("\0", 1);
    h.update(s);
    h.update("\n", 1);
  }
  return h.hexDigest();
}

}  // namespace smokevis
