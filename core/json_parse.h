// Strict JSON parsing for the project's input files (scenes, studies, signs and routes).
// nlohmann::json keeps the last of duplicate keys silently ({"spp": 1, "spp": 2} reads as spp 2);
// a duplicate is almost always a copy-paste mistake, so these files refuse it at its JSON path.
#pragma once

#include <istream>
#include <string>

#include <nlohmann/json.hpp>

namespace smokevis {

// RFC 6901 JSON-pointer escaping of one key ("~" -> "~0", "/" -> "~1").
std::string escapeJsonPointerKey(const std::string& key);

// json::parse, refusing a key that appears twice in one object: throws InputError(file, "/a/0/b",
// "duplicate key ..."). Syntax errors stay nlohmann::json::exception, for the caller's own message.
nlohmann::json parseJsonRejectingDuplicates(const std::string& text, const std::string& file);
nlohmann::json parseJsonRejectingDuplicates(std::istream& in, const std::string& file);

}  // namespace smokevis
