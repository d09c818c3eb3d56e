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
inline uint64_t mixBits(uint64_t v) {
  v ^= v >> 31;
  v *= 0x7fb5d329728ea185ull;
  v ^= v >> 27;
  v *= 0x81dadef4bc2dd44dull;
  v ^= v >> 33;
  return v;
}
inline uint64_t hashCombine(uint64_t a, uint64_t b) { return mixBits(a ^ (mixBits(b) + 0x9e3779b97f4a7c15ull + (a << 6) + (a >> 2))); }

inline uint32_t reverseBits32(uint32_t x) {
  x = (x << 16) | (x >> 16);
  x = ((x & 0x00ff00ffu) << 8) | ((x & 0xff00ff00u) >> 8);
  x = ((x & 0x0f0f0f0fu) << 4) | ((x & 0xf0f0f0f0u) >> 4);
  x = ((x & 0x33333333u) << 2) | ((x & 0xccccccccu) >> 2);
  x = ((x & 0x55555555u) << 1) | ((x & 0xaaaaaaaau) >> 1);
  return x;
}

// Owen scrambling of a 32-bit fixed-point value (nested uniform scramble), Burley 2020 listing 3.
inline uint32_t owenScramble(uint32_t x, uint32_t seed) {
  x = reverseBits32(x);
  x += seed;
  x ^= x * 0x6c50b47cu;
  x ^= x * 0xb82f1e52u;
  x ^= x * 0xc7afe638u;
  x ^= x * 0x8d22f6e6u;
  return reverseBits32(x);
}

// First two Sobol dimensions as 32-bit fractions.
inline uint32_t sobolDim0(uint32_t i) { return reverseBits32(i); }
uint32_t sobolDim1(uint32_t i);

// [0,1) from 32 random bits (keeps 24 bits so the result is strictly below 1 in float).
inline float bitsToUnitFloat(uint32_t x) { return float(x >> 8) * 0x1p-24f; }

class Sampler {
 public:
  explicit Sampler(uint64_t seed = 0) : seed_(seed) {}

  static uint64_t pixelStream(int x, int y) { return (uint64_t(uint32_t(y)) << 32) | uint32_t(x); }
  // Begins sample `index` of stream `stream`; resets the dimension to `dimension`.
  void startStream(uint64_t stream, uint32_t index, uint32_t dimension = 0) {
    stream_hash_ = hashCombine(seed_, stream);
    index_ = index;
    dim_ = dimension;
  }
  void startPixelSample(int x, int y, uint32_t index) { startStream(pixelStream(x, y), index); }

  float get1D() {
    const uint32_t h = dimHash(dim_++);
    const uint32_t i = owenScramble(index_, h);
    return bitsToUnitFloat(owenScramble(sobolDim0(i), h * 0x9e3779b9u + 1u));
  }
  Vec2 get2D() {
    const uint32_t h = dimHash(dim_);
    dim_ += 2;
    const uint32_t i = owenScramble(index_, h);
    return {bitsToUnitFloat(owenScramble(sobolDim0(i), h * 0x9e3779b9u + 1u)),
            bitsToUnitFloat(owenScramble(sobolDim1(i), h * 0x85ebca6bu + 2u))};
  }
  uint32_t dimension() const { return dim_; }
  void setDimension(uint32_t d) { dim_ = d; }
  uint32_t sampleIndex() const { return index_; }
  uint64_t seed() const { return seed_; }

 private:
  uint32_t dimHash(uint32_t d) const { return uint32_t(hashCombine(stream_hash_, d)); }
  uint64_t seed_ = 0;
  uint64_t stream_hash_ = 0;
  uint32_t index_ = 0;
  uint32_t dim_ = 0;
};

}  // namespace smokevis
