#pragma once
// A queued job's journal row for the server tests: study of scene "s" (not held), 3 frames.
#include <string>

#include "server/journal.h"

namespace smokevis::server::testing {

inline JobRow jobRow(const std::string& id, int priority = 0) {
  JobRow r;
  r.id = id;
  // std::string(...) and not operator=(const char*), which trips GCC 12's -Wrestrict false positive.
  r.scene_id = std::string("s");
  r.study_json = std::string(R"({"format":"smokevis-study/1"})");
  r.method = std::string("pt");
  r.study_name = std::string("n");
  r.priority = priority;
  r.frames_total = 3;
  r.submitted_at = "2026-01-01T00:00:00.000Z";
  return r;
}

}  // namespace smokevis::server::testing
