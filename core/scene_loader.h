#pragma once
// Scene JSON ("format": "smokevis-scene/1"), documented in docs/scene-format.md.
// Every error is an InputError naming the file and the JSON path (e.g. /objects/3/material).
#include <string>

#include "core/scene.h"

namespace smokevis {

Scene loadScene(const std::string& path);
// Same, from text; relative asset paths resolve against base_dir; `file` is used in messages.
Scene loadSceneFromString(const std::string& json_text, const std::string& base_dir, const std::string& file);

}  // namespace smokevis
