// Koschmieder's law from the rendered metric: the apparent Weber contrast of a small black target
// inside a uniformly lit, non-absorbing homogeneous medium decays as C(d) = C₀ e^(−K d).
//
// Scene (visibility_furnace.h): white furnace, background radiance L_e exactly; the black target
// has no radiance of its own, so its pixels see only airlight L_e (1 − e^(−K d)) and
// C(d) = −e^(−K d) (C₀ = −1). The target also shadows the airlight in its immediate neighbourhood
// (a sink in the radiance field); for a square of half-side r that deficit is ≈ σ r / 2 of L_e and,
// being a property of the target, is the same for every d — a constant factor on C that the decay
// check C(d)/C(d₀) is blind to and the absolute check absorbs (σ r / 2 = 0.0125 here).
//
// Variance: pixel-to-pixel scatter gives the standard error of C (renderedContrast); the test
// requires it below 1.5 % so the 5 % bound is meaningful (3σ < 5 %).
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "core/geometry.h"
#include "tests/validation/visibility_furnace.h"

namespace smokevis {
namespace {

using namespace smokevis::testing;

TEST(VisibilityValidation, KoschmiederContrastDecay) {
  const float K = 0.5f, h = 6.0f, size = 0.1f;
  const double le = 100;
  FurnaceScene f = furnaceScene(h, le, K, size, 0.0);
  RayTracer tracer(f.scene);
  SignViewParams p;
  p.width = p.height = 24;
  // 512 spp: at d = 3 m (|C| = 0.22) 256 spp left the contrast's standard error at 1.8 % of |C|,
  // above the 1.5 % this test requires of itself (measured 0.0041 vs 0.0033).
  p.settings.spp = 512;
  p.settings.seed = 7;
  p.occlusion = false;
  std::vector<double> d = {1.0, 2.0, 3.0}, c;
  for (double dist : d) {
    const SignView v = renderSignView(f.scene, tracer, f.target, {0, 0, float(dist)}, p);
    ASSERT_TRUE(v.contrast.valid) << v.contrast.reason;
    const double expect = -std::exp(-K * dist);
    SCOPED_TRACE("d = " + std::to_string(dist));
    std::printf("  d = %.1f m  C = %.5f +- %.5f  Koschmieder -exp(-K d) = %.5f  (%+.2f %%)  L_bg = %.3f cd/m2\n", dist,
                v.contrast.contrast, v.contrast.contrast_stderr, expect, 100 * (v.contrast.contrast / expect - 1),
                v.contrast.l_bg);
    // Background is the furnace radiance.
    EXPECT_NEAR(v.contrast.l_bg, le, 0.01 * le);
    EXPECT_LT(v.contrast.contrast_stderr, 0.015 * std::fabs(expect));
    EXPECT_NEAR(v.contrast.contrast, expect, 0.05 * std::fabs(expect));
    c.push_back(v.contrast.contrast);
  }
  // The decay itself: ratios against the nearest distance, and the fitted extinction.
  for (size_t i = 1; i < d.size(); ++i) {
    const double ratio = c[i] / c[0], expect = std::exp(-K * (d[i] - d[0]));
    EXPECT_NEAR(ratio, expect, 0.05 * expect) << "d = " << d[i];
  }
  const double k_fit = -std::log(c.back() / c.front()) / (d.back() - d.front());
  EXPECT_NEAR(k_fit, K, 0.05 * K);
}

}  // namespace
}  // namespace smokevis
