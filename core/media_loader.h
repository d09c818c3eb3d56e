#pragma once
// The scene JSON's "media" section -> Scene::media. Implemented with core/media.h.
#include <string>

#include <nlohmann/json.hpp>

#include "core/scene.h"

namespace smokevis {

// `media` is the JSON array under /media; `file` and `base_dir` for messages and relative paths.
// Throws InputError naming the file and the JSON path (/media/<i>/...).
void loadMediaSection(const nlohmann::json& media, const std::string& file, const std::string& base_dir, Scene& scene);

}  // namespace smokevis
