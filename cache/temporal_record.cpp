#include "cache/temporal_record.h"

#include <algorithm>
#include <string>

#include "core/error.h"

namespace smokevis {

TimeAxis::TimeAxis(std::vector<double> keyframes) : T_(std::move(keyframes)) {
  for (size_t i = 0; i < T_.size(); ++i)
    if (!std::isfinite(T_[i]))
      throw InputError("", "keyframes/" + std::to_string(i), "keyframe time must be a finite number of seconds");
  std::sort(T_.begin(), T_.end());
  T_.erase(std::unique(T_.begin(), T_.end()), T_.end());
}

int TimeAxis::append(double T) {
  if (!std::isfinite(T)) throw InputError("", "keyframe", "keyframe time must be a finite number of seconds");
  if (!T_.empty() && !(T > T_.back()))
    throw InputError("", "keyframe",
                     "an appended keyframe must come after the last known one (" + std::to_string(T_.back()) + " s)");
  T_.push_back(T);
  return int(T_.size()) - 1;
}

int TimeAxis::segmentOf(double t) const {
  if (T_.empty()) return 0;
  const auto it = std::upper_bound(T_.begin(), T_.end(), t);  // first T > t
  const int n = int(it - T_.begin()) - 1;
  return std::clamp(n, 0, int(T_.size()) - 1);
}

void quadraticWeights(double t0, double t1, double t2, double t, double w[3]) {
  if (!(t2 > t0) || !(t1 > t0) || !(t2 > t1)) {
    w[0] = 1, w[1] = 0, w[2] = 0;
    return;
  }
  w[0] = (t - t1) * (t - t2) / ((t0 - t1) * (t0 - t2));
  w[1] = (t - t0) * (t - t2) / ((t1 - t0) * (t1 - t2));
  w[2] = (t - t0) * (t - t1) / ((t2 - t0) * (t2 - t1));
}

double fadeWeight(const TimeAxis& axis, int n_s, int n_e, double t) {
  const int N = axis.size();
  if (N == 0) return 1.0;
  const double Ts = axis[n_s], Te = axis[n_e];
  if (t < Ts) {
    if (n_s == 0) return 1.0;  // smoke constant before T_0
    const double Tb = axis[n_s - 1];
    return t <= Tb ? 0.0 : (t - Tb) / (Ts - Tb);
  }
  if (t > Te) {
    if (n_e >= N - 1) return 1.0;  // open end: smoke constant after the last keyframe
    const double Ta = axis[n_e + 1];
    return t >= Ta ? 0.0 : 1.0 - (t - Te) / (Ta - Te);
  }
  return 1.0;
}

}  // namespace smokevis
