#include "client/progress_line.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace smokevis::client {

std::string formatDuration(double s) {
  if (!(s >= 0) || !std::isfinite(s)) return "--:--";
  const long t = long(std::lround(s));
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%02ld:%02ld", t / 60, t % 60);
  return buf;
}

ProgressLine::ProgressLine(std::string label)
    : label_(std::move(label)), tty_(::isatty(2)), start_(std::chrono::steady_clock::now()), last_(start_) {}

void ProgressLine::update(double f, const std::string& detail, double eta) {
  f = std::clamp(f, 0.0, 1.0);
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  if (eta < 0 && f > 0.01) eta = elapsed / f * (1 - f);
  if (tty_) {
    if (drawn_ && now - last_ < std::chrono::milliseconds(100) && f < 1) return;
    last_ = now;
    const int width = 30, fill = int(f * width);
    std::string bar(size_t(fill), '#');
    bar.resize(width, '-');
    std::fprintf(stderr, "\r%s [%s] %5.1f%% %s ETA %s %s\033[K", label_.c_str(), bar.c_str(), 100 * f,
                 formatDuration(elapsed).c_str(), formatDuration(eta).c_str(), detail.c_str());
    drawn_ = true;
  } else {
    const int decile = int(f * 10);
    if (decile == last_decile_) return;
    last_decile_ = decile;
    std::fprintf(stderr, "%s %5.1f%% elapsed %s ETA %s %s\n", label_.c_str(), 100 * f,
                 formatDuration(elapsed).c_str(), formatDuration(eta).c_str(), detail.c_str());
  }
  std::fflush(stderr);
}

void ProgressLine::finish(const std::string& detail) {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (tty_) std::fprintf(stderr, "\r\033[K");
  std::fprintf(stderr, "%s done in %s %s\n", label_.c_str(), formatDuration(elapsed).c_str(), detail.c_str());
  std::fflush(stderr);
}

}  // namespace smokevis::client
