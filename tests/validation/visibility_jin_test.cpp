// Jin's relation from the rendered metric: for a light-emitting sign the threshold distance
// S = (1/K) ln(B_E0 / (δ_c k L)) is inversely proportional to the extinction coefficient, so it
// halves when K doubles. (Jin, SFPE Handbook, literature.md §3.1.)
//
// Scene (visibility_furnace.h): an emitting sign of luminance L_s = 2 L_e in the white furnace;
// its apparent luminance is L_s e^(−K d) + L_e (1 − e^(−K d)) against the background L_e, so
// C(d) = (L_s/L_e − 1) e^(−K d) and S = ln(C₀/δ_c)/K. The threshold distance is found from rendered
// contrasts on a ladder of distances (log-linear interpolation between the bracketing pair), for K
// and 2K; their ratio must be 2 within 10 %.
#include <cmath>

#include <gtest/gtest.h>

#include "core/geometry.h"
#include "tests/validation/visibility_furnace.h"

namespace smokevis {
namespace {

using namespace smokevis::testing;

double thresholdDistance(float K, double threshold, const std::vector<double>& ladder) {
  const double le = 50;
  FurnaceScene f = furnaceScene(7.0f, le, K, 0.2f, 2 * le);
  RayTracer tracer(f.scene);
  SignViewParams p;
  p.width = p.height = 24;
  p.settings.spp = 128;
  p.settings.seed = 11;
  p.occlusion = false;
  p.contrast.threshold = threshold;
  double prev_d = 0, prev_c = 0;
  for (size_t i = 0; i < ladder.size(); ++i) {
    const SignView v = renderSignView(f.scene, tracer, f.target, {0, 0, float(ladder[i])}, p);
    EXPECT_TRUE(v.contrast.valid) << v.contrast.reason;
    const double c = std::fabs(v.contrast.contrast);
    EXPECT_GT(v.contrast.contrast, 0);  // an emitting sign brighter than its surround
    if (i > 0 && prev_c >= threshold && c < threshold) {
      const double a = std::log(prev_c), b = std::log(c), t = std::log(threshold);
      return prev_d + (a - t) / (a - b) * (ladder[i] - prev_d);
    }
    prev_d = ladder[i];
    prev_c = c;
  }
  ADD_FAILURE() << "contrast did not cross the threshold " << threshold << " on the ladder";
  return NAN;
}

TEST(VisibilityValidation, JinThresholdDistanceHalvesWhenKDoubles) {
  const double threshold = 0.1;  // S = ln(1 / 0.1) / K = 2.30 / K for C₀ = 1
  const double s1 = thresholdDistance(0.5f, threshold, {1, 2, 3, 4, 5, 6});
  const double s2 = thresholdDistance(1.0f, threshold, {0.5, 1, 1.5, 2, 2.5, 3});
  EXPECT_NEAR(s1 / s2, 2.0, 0.2) << "S(K) = " << s1 << " m, S(2K) = " << s2 << " m";
  // And each against Jin/Koschmieder's S = ln(C₀/δ_c)/K, more loosely (ladder interpolation).
  EXPECT_NEAR(s1, std::log(1.0 / threshold) / 0.5, 0.1 * std::log(1.0 / threshold) / 0.5);
  EXPECT_NEAR(s2, std::log(1.0 / threshold) / 1.0, 0.1 * std::log(1.0 / threshold) / 1.0);
}

}  // namespace
}  // namespace smokevis
