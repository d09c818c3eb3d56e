#pragma once
// ProgressLine: a one-line progress bar with ETA on stderr for long remote work (uploads, watched jobs) (redrawn at most 10 times a second; plain lines when
// stderr is not a terminal, at most one per 10 % step).
#include <chrono>
#include <string>

namespace smokevis::client {

class ProgressLine {
 public:
  explicit ProgressLine(std::string label);
  // fraction in [0,1]; eta_seconds < 0 = estimate from elapsed time.
  void update(double fraction, const std::string& detail = "", double eta_seconds = -1);
  void finish(const std::string& detail = "");

 private:
  std::string label_;
  bool tty_;
  std::chrono::steady_clock::time_point start_, last_;
  int last_decile_ = -1;
  bool drawn_ = false;
};

std::string formatDuration(double seconds);

}  // namespace smokevis::client
