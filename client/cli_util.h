#pragma once
// Small helpers shared by the rendering subcommands (render, illuminance, compare).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include <unistd.h>

#include "client/commands.h"
#include "core/error.h"
#include "core/input_check.h"
#include "core/scene_loader.h"

namespace smokevis::client {

// The in-process commands' scene: read first in a child process (core/input_check.h), so that a
// file which crashes its reader (a corrupt .vdb) is an error naming the file, not an abort.
inline Scene loadCheckedScene(const std::string& path) {
  checkSceneInChild(path);
  return loadScene(path);
}

// Output file whose directory must exist; `what` names the option in the message.
inline void requireWritableOutput(const std::string& path, const std::string& option) {
  if (path.empty()) return;
  const std::filesystem::path p(path);
  const auto dir = p.has_parent_path() ? p.parent_path() : std::filesystem::path(".");
  if (!std::filesystem::is_directory(dir))
    throw UsageError(option + " " + path + ": directory " + dir.string() + " does not exist; create it first");
}

inline void requireExtension(const std::string& path, const std::string& ext, const std::string& option) {
  const std::string e = std::filesystem::path(path).extension().string();
  std::string lower;
  for (char c : e) lower += char(std::tolower(static_cast<unsigned char>(c)));
  if (lower != ext) throw UsageError(option + " " + path + ": expected a " + ext + " file name");
}

// Progress bar with ETA on stderr (only when stderr is a terminal).
class ProgressBar {
 public:
  explicit ProgressBar(std::string label) : label_(std::move(label)), tty_(isatty(2)), t0_(clock::now()) {}
  bool operator()(double f) {
    if (!tty_) return true;
    const double el = std::chrono::duration<double>(clock::now() - t0_).count();
    if (f < 1.0 && el - last_ < 0.2) return true;
    last_ = el;
    const int w = 30, n = int(std::lround(f * w));
    const double eta = f > 0 ? el * (1 - f) / f : 0;
    std::fprintf(stderr, "\r%s [%.*s%*s] %5.1f%%  %6.1f s elapsed, ETA %6.1f s", label_.c_str(), n,
                 "==============================", w - n, "", 100 * f, el, eta);
    if (f >= 1.0) std::fprintf(stderr, "\n");
    std::fflush(stderr);
    return true;
  }

 private:
  using clock = std::chrono::steady_clock;
  std::string label_;
  bool tty_;
  clock::time_point t0_;
  double last_ = -1;
};

}  // namespace smokevis::client
