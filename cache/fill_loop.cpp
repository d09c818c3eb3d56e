#include "cache/fill_loop.h"

#include <algorithm>

namespace smokevis {

std::vector<std::vector<uint32_t>> coarseToFineBatches(int width, int height, int coarsest_stride) {
  std::vector<std::vector<uint32_t>> out;
  std::vector<uint8_t> seen(size_t(width) * size_t(height), 0);
  int s = 1;
  while (s * 2 <= std::max(coarsest_stride, 1)) s *= 2;
  for (; s >= 1; s /= 2) {
    for (int sub = 0; sub < 4; ++sub) {
      std::vector<uint32_t> b;
      for (int y = 0; y < height; y += s)
        for (int x = 0; x < width; x += s) {
          if ((((x / s) & 1) | (((y / s) & 1) << 1)) != sub) continue;
          const size_t i = size_t(y) * width + x;
          if (seen[i]) continue;
          seen[i] = 1;
          b.push_back(uint32_t(i));
        }
      if (!b.empty()) out.push_back(std::move(b));
    }
  }
  return out;
}

}  // namespace smokevis
