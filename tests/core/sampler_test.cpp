#include "core/sampler.h"

#include <gtest/gtest.h>

#include <set>

using namespace smokevis;

TEST(Sampler, SobolDimension1MatchesKnownPrefix) {
  // Second Sobol dimension in natural (not Gray-code) order: direction numbers 1/2, 3/4, 5/8.
  const double expect[8] = {0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875};
  for (uint32_t i = 0; i < 8; ++i) EXPECT_DOUBLE_EQ(sobolDim1(i) * 0x1p-32, expect[i]) << i;
}

TEST(Sampler, OwenScrambledPairsAreStratifiedForPowerOfTwoCounts) {
  // A (0,2)-sequence: the first 2^m points of every 2D pair fill each elementary interval of
  // area 2^-m exactly once, for every dimension pair and every stream.
  Sampler s(42);
  for (uint64_t stream : {0ull, 17ull, 123456789ull}) {
    for (uint32_t pair = 0; pair < 8; ++pair) {
      const int m = 6, n = 1 << m;
      for (int k = 0; k <= m; ++k) {  // intervals of 2^k x 2^(m-k) cells
        std::set<int> cells;
        for (int i = 0; i < n; ++i) {
          s.startStream(stream, uint32_t(i), 2 * pair);
          const Vec2 u = s.get2D();
          ASSERT_GE(u.x, 0.0f);
          ASSERT_LT(u.x, 1.0f);
          ASSERT_GE(u.y, 0.0f);
          ASSERT_LT(u.y, 1.0f);
          cells.insert(int(u.x * float(1 << k)) * (1 << (m - k)) + int(u.y * float(1 << (m - k))));
        }
        EXPECT_EQ(int(cells.size()), n) << "stream " << stream << " pair " << pair << " k " << k;
      }
    }
  }
}

TEST(Sampler, OneDimensionalValuesAreStratified) {
  Sampler s(3);
  std::set<int> cells;
  for (int i = 0; i < 256; ++i) {
    s.startPixelSample(5, 9, uint32_t(i));
    s.setDimension(11);
    cells.insert(int(s.get1D() * 256.0f));
  }
  EXPECT_EQ(cells.size(), 256u);
}

TEST(Sampler, DeterministicPerStreamAndDecorrelatedAcrossStreams) {
  Sampler a(1), b(1), c(2);
  a.startPixelSample(3, 4, 10);
  b.startPixelSample(3, 4, 10);
  c.startPixelSample(3, 4, 10);
  const float a0 = a.get1D(), b0 = b.get1D(), c0 = c.get1D();
  EXPECT_EQ(a0, b0);
  EXPECT_NE(a0, c0);  // another seed
  // Mean and correlation of dimension pairs across many pixels are those of uniform numbers.
  Sampler s(9);
  double m0 = 0, m1 = 0, m01 = 0;
  const int N = 20000;
  for (int i = 0; i < N; ++i) {
    s.startPixelSample(i % 200, i / 200, 0);
    const float x = s.get1D();
    s.setDimension(7);
    const float y = s.get1D();
    m0 += x;
    m1 += y;
    m01 += (x - 0.5) * (y - 0.5);
  }
  EXPECT_NEAR(m0 / N, 0.5, 0.01);
  EXPECT_NEAR(m1 / N, 0.5, 0.01);
  EXPECT_NEAR(m01 / N, 0.0, 0.005);
}

TEST(Sampler, FastPathIsBitForBitItsDefinition) {
  // get1D/get2D skip the bit reversals that cancel and look sobolDim1 up by bytes; the numbers must
  // be exactly those of the definition in sampler.h: h = hash(seed, stream, dimension),
  // i = owenScramble(index, h), u = owenScramble(sobolDim_k(i), h * c_k + k + 1).
  auto naiveReverse = [](uint32_t x) {
    uint32_t r = 0;
    for (int k = 0; k < 32; ++k) r |= ((x >> k) & 1u) << (31 - k);
    return r;
  };
  uint64_t state = 12345;
  for (int n = 0; n < 200000; ++n) {
    state = mixBits(state + 1);
    const uint32_t r = uint32_t(state);
    ASSERT_EQ(reverseBits32(r), naiveReverse(r)) << r;
    ASSERT_EQ(detail::sobolDim1Reversed(r), reverseBits32(sobolDim1(reverseBits32(r)))) << r;
  }
  for (uint64_t seed : {uint64_t{0}, uint64_t{7}, uint64_t{0xdeadbeefcafe}}) {
    Sampler s(seed);
    for (uint64_t stream : {uint64_t{0}, uint64_t{3}, Sampler::pixelStream(17, 91), uint64_t{0xffffffffffff}}) {
      for (uint32_t index : {0u, 1u, 2u, 31u, 1000u, 65535u, 0x7fffffffu, 0xffffffffu}) {
        // Dimensions past detail::kMixedDimensions (256) hash without the table.
        for (uint32_t dim = 0; dim < 300; dim += (dim < 40 || (dim >= 250 && dim < 262)) ? 1 : 19) {
          const uint32_t h = uint32_t(hashCombine(hashCombine(seed, stream), dim));
          const uint32_t i = owenScramble(index, h);
          const float x = bitsToUnitFloat(owenScramble(sobolDim0(i), h * 0x9e3779b9u + 1u));
          const float y = bitsToUnitFloat(owenScramble(sobolDim1(i), h * 0x85ebca6bu + 2u));
          s.startStream(stream, index, dim);
          ASSERT_EQ(s.get1D(), x);
          ASSERT_EQ(s.dimension(), dim + 1);
          s.setDimension(dim);
          const Vec2 u = s.get2D();
          ASSERT_EQ(u.x, x);
          ASSERT_EQ(u.y, y);
          ASSERT_EQ(s.dimension(), dim + 2);
        }
      }
    }
  }
}
