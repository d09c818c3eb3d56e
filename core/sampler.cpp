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

constexpr uint32_t reverseBits32Constexpr(uint32_t x) {
  uint32_t r = 0;
  for (int k = 0; k < 32; ++k) r |= ((x >> k) & 1u) << (31 - k);
  return r;
}

// Table of detail::sobolDim1Reversed: entry [j][b] is reverse(sobolDim1(reverse(b << 8j))), i.e.
// the XOR of reverse(kDim1[31 - 8j - k]) over the set bits k of byte b.
constexpr detail::SobolDim1ReversedTable makeDim1Reversed() {
  detail::SobolDim1ReversedTable r{};
  for (int j = 0; j < 4; ++j)
    for (uint32_t b = 0; b < 256; ++b) {
      uint32_t x = 0;
      for (int k = 0; k < 8; ++k)
        if ((b >> k) & 1u) x ^= reverseBits32Constexpr(kDim1[31 - (8 * j + k)]);
      r.t[j][b] = x;
    }
  return r;
}
}  // namespace

namespace detail {
constinit const SobolDim1ReversedTable kSobolDim1Reversed = makeDim1Reversed();
namespace {
constexpr MixedDimensionTable makeMixedDimensions() {
  MixedDimensionTable r{};
  for (uint32_t d = 0; d < kMixedDimensions; ++d) r.t[d] = mixBits(d);
  return r;
}
}  // namespace
constinit const MixedDimensionTable kMixedDimension = makeMixedDimensions();
}  // namespace detail

uint32_t sobolDim1(uint32_t i) {
  uint32_t x = 0;
  for (int k = 0; i; i >>= 1, ++k)
    if (i & 1u) x ^= kDim1[k];
  return x;
}

}  // namespace smokevis
