#pragma once
// Low-discrepancy sampling: shuffled, Owen-scrambled Sobol (0,2)-sequence padded over dimensions,
// after Burley, "Practical Hash-based Owen Scrambling" (JCGT 9(4), 2020), with the hash of
// Laine & Karras (2011) in Burley's form for nested uniform (Owen) scrambling.
//
// Every pair of dimensions (d, d+1) uses the first two Sobol dimensions (van der Corput and the
// x+1 polynomial, whose generator is Pascal's triangle mod 2), which form a (0,2)-sequence; pairs are
// decorrelated by shuffling the sample index (a nested uniform scramble of the index, which keeps the
// first 2^m points a permutation of themselves, so power-of-two sample counts stay stratified) and
// by independent Owen scrambles per coordinate, all seeded by hash(seed, stream, dimension).
//
// Streams: a stream is e.g. one pixel (pixelStream(x, y)) or one cache record; sample `index` of a
// stream gives the same numbers whatever thread draws it and in whatever order, which makes images
// bit-identical for any thread count. The number of dimensions is unlimited (no table), so paths of
// any length stay low-discrepancy per bounce.
#include <cstdint>

#include "core/vecmath.h"

namespace smokevis {

// 64-bit mixer (splitmix64 finaliser / Stafford variant 13).
constexpr uint64_t mixBits(uint64_t v) {
  v ^= v >> 31;
  v *= 0x7fb5d329728ea185ull;
  v ^= v >> 27;
  v *= 0x81dadef4bc2dd44dull;
  v ^= v >> 33;
  return v;
}
inline uint64_t hashCombine(uint64_t a, uint64_t b) { return mixBits(a ^ (mixBits(b) + 0x9e3779b97f4a7c15ull + (a << 6) + (a >> 2))); }

inline uint32_t reverseBits32(uint32_t x) {
  x = __builtin_bswap32(x);  // bytes (one instruction), then nibbles, pairs, bits
  x = ((x & 0x0f0f0f0fu) << 4) | ((x & 0xf0f0f0f0u) >> 4);
  x = ((x & 0x33333333u) << 2) | ((x & 0xccccccccu) >> 2);
  x = ((x & 0x55555555u) << 1) | ((x & 0xaaaaaaaau) >> 1);
  return x;
}

// The Laine-Karras permutation in Burley's form, acting on bit-reversed values: it only ever
// flips a bit as a function of the less significant (here: of the more significant, once reversed)
// bits, which is what makes owenScramble a nested uniform scramble.
inline uint32_t laineKarrasPermutation(uint32_t x, uint32_t seed) {
  x += seed;
  x ^= x * 0x6c50b47cu;
  x ^= x * 0xb82f1e52u;
  x ^= x * 0xc7afe638u;
  x ^= x * 0x8d22f6e6u;
  return x;
}

// Owen scrambling of a 32-bit fixed-point value (nested uniform scramble), Burley 2020 listing 3.
inline uint32_t owenScramble(uint32_t x, uint32_t seed) {
  return reverseBits32(laineKarrasPermutation(reverseBits32(x), seed));
}

// First two Sobol dimensions as 32-bit fractions (sobolDim1: the textbook XOR over the direction
// numbers of the set bits of i; the sampler uses an equivalent byte-table form, see sampler.cpp).
inline uint32_t sobolDim0(uint32_t i) { return reverseBits32(i); }
uint32_t sobolDim1(uint32_t i);

namespace detail {
// reverseBits32(sobolDim1(reverseBits32(r))) by four byte lookups (the map is linear over GF(2),
// so it is the XOR of its values on the four bytes of r): the sampler's dimension-1 coordinate
// without the 32-step, branchy loop over the bits of the shuffled index.
struct alignas(64) SobolDim1ReversedTable {
  uint32_t t[4][256];
};
extern const SobolDim1ReversedTable kSobolDim1Reversed;  // 4 KiB, constant-initialised
inline uint32_t sobolDim1Reversed(uint32_t r) {
  const auto& t = kSobolDim1Reversed.t;
  return t[0][r & 0xffu] ^ t[1][(r >> 8) & 0xffu] ^ t[2][(r >> 16) & 0xffu] ^ t[3][r >> 24];
}
// mixBits(d) for the first kMixedDimensions dimensions (a path vertex uses 6-8 of them), so a
// sampler dimension costs one mixBits instead of two; later dimensions compute it.
constexpr uint32_t kMixedDimensions = 256;
struct MixedDimensionTable {
  uint64_t t[kMixedDimensions];
};
extern const MixedDimensionTable kMixedDimension;  // 2 KiB, constant-initialised
inline uint64_t mixedDimension(uint32_t d) { return d < kMixedDimensions ? kMixedDimension.t[d] : mixBits(d); }
}  // namespace detail

// [0,1) from 32 random bits (keeps 24 bits so the result is strictly below 1 in float).
inline float bitsToUnitFloat(uint32_t x) { return float(x >> 8) * 0x1p-24f; }

class Sampler {
 public:
  explicit Sampler(uint64_t seed = 0) : seed_(seed) {}

  static uint64_t pixelStream(int x, int y) { return (uint64_t(uint32_t(y)) << 32) | uint32_t(x); }
  // Begins sample `index` of stream `stream`; resets the dimension to `dimension`.
  void startStream(uint64_t stream, uint32_t index, uint32_t dimension = 0) {
    stream_hash_ = hashCombine(seed_, stream);
    // hashCombine(stream_hash_, d) = mixBits(a ^ (mixBits(d) + (0x9e37... + (a << 6) + (a >> 2))))
    // with a = stream_hash_: the part that does not depend on d, once per stream (sums mod 2^64).
    stream_add_ = 0x9e3779b97f4a7c15ull + (stream_hash_ << 6) + (stream_hash_ >> 2);
    index_ = index;
    index_reversed_ = reverseBits32(index);
    dim_ = dimension;
  }
  void startPixelSample(int x, int y, uint32_t index) { startStream(pixelStream(x, y), index); }

  // By definition (h = dimHash(d), i = owenScramble(index, h), the shuffled index):
  //   get1D = owenScramble(sobolDim0(i), h * 0x9e3779b9 + 1)
  //   get2D = (get1D, owenScramble(sobolDim1(i), h * 0x85ebca6b + 2))
  // computed here with the bit reversals that cancel removed (sobolDim0 is a reversal, and
  // owenScramble begins with one), bit for bit the same numbers (tests/core/sampler_test.cpp).
  float get1D() {
    const uint32_t h = dimHash(dim_++);
    const uint32_t i = reverseBits32(laineKarrasPermutation(index_reversed_, h));  // shuffled index
    return bitsToUnitFloat(reverseBits32(laineKarrasPermutation(i, h * 0x9e3779b9u + 1u)));
  }
  Vec2 get2D() {
    const uint32_t h = dimHash(dim_);
    dim_ += 2;
    const uint32_t ir = laineKarrasPermutation(index_reversed_, h);  // reverseBits32(shuffled index)
    const uint32_t i = reverseBits32(ir);
    return {bitsToUnitFloat(reverseBits32(laineKarrasPermutation(i, h * 0x9e3779b9u + 1u))),
            bitsToUnitFloat(reverseBits32(laineKarrasPermutation(detail::sobolDim1Reversed(ir), h * 0x85ebca6bu + 2u)))};
  }
  uint32_t dimension() const { return dim_; }
  void setDimension(uint32_t d) { dim_ = d; }
  uint32_t sampleIndex() const { return index_; }
  uint64_t seed() const { return seed_; }

 private:
  // uint32_t(hashCombine(stream_hash_, d)), bit for bit.
  uint32_t dimHash(uint32_t d) const { return uint32_t(mixBits(stream_hash_ ^ (detail::mixedDimension(d) + stream_add_))); }
  uint64_t seed_ = 0;
  uint64_t stream_hash_ = 0;
  uint64_t stream_add_ = 0x9e3779b97f4a7c15ull;  // of stream_hash_ = 0
  uint32_t index_ = 0;
  uint32_t index_reversed_ = 0;  // reverseBits32(index_)
  uint32_t dim_ = 0;
};

}  // namespace smokevis
