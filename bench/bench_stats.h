// Statistics shared by the benchmarks (header-only: every bench/*.cpp is its own program).
#pragma once

#include <algorithm>
#include <vector>

namespace smokevis::bench {

// Median of the values (mean of the two middle ones for an even count); 0 for none.
inline double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

}  // namespace smokevis::bench
