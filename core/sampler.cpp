#include "core/sampler.h"

#include <array>

namespace smokevis {

namespace {
// Direction numbers of Sobol dimension 1 (primitive polynomial x + 1, m_1 = 1):
// v_0 = 2^31, v_k = v_{k-1} xor (v_{k-1} >> 1).
constexpr std::array<uint32_t, 32> makeDim1() {
  std::array<uint32_t, 32> v{};
  v[0] = 0x80000000u;
  for (int k = 1; k < 32; ++k) v[k] = v[k - 1] ^ (v[k - 1] >> 1);
  return v;
}
constexpr std::array<uint32_t, 32> kDim1 = makeDim1();
}  // namespace

uint32_t sobolDim1(uint32_t i) {
  uint32_t x = 0;
  for (int k = 0; i; i >>= 1, ++k)
    if (i & 1u) x ^= kDim1[k];
  return x;
}

}  // namespace smokevis
