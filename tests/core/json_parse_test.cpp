// Strict JSON parsing: a key given twice in one object is refused at its JSON path (nlohmann::json
// alone keeps the last one silently); the same key in different objects, and syntax errors, are not
// duplicates.
#include "core/json_parse.h"

#include <sstream>

#include <gtest/gtest.h>

#include "core/error.h"

namespace smokevis {
namespace {

std::string duplicateAt(const std::string& text) {
  try {
    parseJsonRejectingDuplicates(text, "f.json");
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "f.json");
    EXPECT_NE(std::string(e.what()).find("duplicate key"), std::string::npos) << e.what();
    return e.field();
  }
  return "(accepted)";
}

TEST(JsonParse, DuplicateKeysRefusedAtTheirPath) {
  EXPECT_EQ(duplicateAt(R"({"a": 1, "a": 2})"), "/a");
  EXPECT_EQ(duplicateAt(R"({"a": {"b": 1, "c": [0, {"d": 1, "d": 1}]}})"), "/a/c/1/d");
  EXPECT_EQ(duplicateAt(R"({"x/y": {"~k": 1, "~k": 2}})"), "/x~1y/~0k");  // RFC 6901 escaping
  EXPECT_EQ(duplicateAt(R"([{"a": 1}, {"a": 2}, {"b": 1, "b": 1}])"), "/2/b");
}

TEST(JsonParse, SameKeyInOtherObjectsAndSyntaxErrors) {
  const nlohmann::json j = parseJsonRejectingDuplicates(R"({"a": {"k": 1}, "b": {"k": 2}, "k": 3})", "f.json");
  EXPECT_EQ(j["b"]["k"], 2);
  EXPECT_EQ(j["k"], 3);
  std::istringstream in(R"({"s": [1, 2], "t": {"s": 1}})");
  EXPECT_EQ(parseJsonRejectingDuplicates(in, "f.json")["t"]["s"], 1);
  EXPECT_THROW(parseJsonRejectingDuplicates("{\"a\": }", "f.json"), nlohmann::json::exception);
  EXPECT_EQ(escapeJsonPointerKey("a/b~c"), "a~1b~0c");
}

}  // namespace
}  // namespace smokevis
