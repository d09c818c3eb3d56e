// The observer's rendered view of a sign, end to end through the path tracer, in scenes without a
// medium where the answer is exact: inside a uniformly emitting enclosure (radiance L_e everywhere)
// an emitting sign of luminance L_s has contrast L_s / L_e − 1, zero veiling luminance, and an
// obstruction removes exactly the sign pixels it covers.
#include "study/sign_view.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

#include "core/geometry.h"
#include "core/media.h"
#include "core/scene_loader.h"
#include "tests/cache/volume_test_scenes.h"
#include "tests/common/test_scenes.h"
#include "tests/validation/visibility_furnace.h"

namespace smokevis {
namespace {

using namespace smokevis::testing;

struct FurnaceSign {
  Scene scene;
  SignSurface sign;
};

FurnaceSign furnaceWithSign(double le, double ls) {
  FurnaceSign f;
  Scene& s = f.scene;
  s.object_names = {"enclosure", "EXIT-1", "pillar"};
  const uint32_t black = addMaterial(s, 0.0f, "black");
  addEmittingEnclosure(s, 5.0f, le, black);
  // The sign: 0.4 × 0.2 m at z = 0 facing +z, luminance ls (object 1).
  const int32_t id = addAreaLightQuad(s, {-0.2f, -0.1f, 0}, {0.2f, -0.1f, 0}, {0.2f, 0.1f, 0}, {-0.2f, 0.1f, 0}, ls, black);
  for (uint32_t t = s.lights[id].tri_begin; t < s.lights[id].tri_begin + 2; ++t) s.mesh.object[t] = 1;
  f.sign = signSurfaceFromScene(s, "EXIT-1");
  return f;
}

TEST(SignView, ContrastOfAnEmittingSignInAnEmittingEnclosure) {
  const double le = 10, ls = 25;  // C = 1.5
  FurnaceSign f = furnaceWithSign(le, ls);
  RayTracer tracer(f.scene);
  SignViewParams p;
  p.width = p.height = 32;
  p.settings.spp = 4;
  p.veiling = true;
  p.veiling_samples = 2;
  const SignView v = renderSignView(f.scene, tracer, f.sign, {0.3f, 0.2f, 3.0f}, p);
  ASSERT_TRUE(v.contrast.valid) << v.contrast.reason;
  EXPECT_FALSE(v.masks.cut_by_frame);
  EXPECT_GT(v.contrast.sign_pixels, 60);
  // Emitters seen directly: no noise, exact luminances.
  EXPECT_NEAR(v.contrast.l_sign, ls, 1e-3 * ls);
  EXPECT_NEAR(v.contrast.l_bg, le, 1e-3 * le);
  EXPECT_NEAR(v.contrast.contrast, ls / le - 1, 2e-3);
  EXPECT_TRUE(v.contrast.visible);
  ASSERT_TRUE(v.veiling.computed);
  EXPECT_NEAR(v.veiling.veil_sign, 0.0, 1e-3 * ls);  // no medium: no airlight
  EXPECT_NEAR(v.veiling.veil_bg, 0.0, 1e-3 * le);
  EXPECT_NEAR(v.veiling.transmittance, 1.0, 1e-6);
  EXPECT_NEAR(v.veiling.intrinsic_contrast, ls / le - 1, 2e-3);

  VisibilityRow row;
  row.distance_m = 3;
  row.k_mean = 0.5;
  fillRenderedColumns(row, v);
  EXPECT_TRUE(row.has_rendered && row.rendered_valid && row.rendered_visible && row.has_veiling);
  EXPECT_NEAR(row.rendered_visibility_m, 3 + std::log(1.5 / 0.05) / 0.5, 0.01);

  const auto dir = std::filesystem::temp_directory_path() / "smokevis_sign_view_test";
  std::filesystem::remove_all(dir);
  const FrameFiles files = writeSignViewFrames(v, dir.string(), "t0_p0_EXIT-1");
  setFrameColumns(row, files);
  EXPECT_EQ(row.frame_false_colour, "frames/t0_p0_EXIT-1_fc.png");
  for (const auto& f : {files.false_colour, files.preview, files.exr}) EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  if (!std::getenv("SMOKEVIS_KEEP_TEST_OUTPUT")) std::filesystem::remove_all(dir);
}

TEST(SignView, ObstructionRemovesSignPixels) {
  FurnaceSign f = furnaceWithSign(10, 25);
  // A thin black pillar in front of the left half of the sign (object 2).
  const uint32_t black = 0;
  const uint32_t first = f.scene.addQuad({-0.25f, -0.3f, 0.5f}, {0.0f, -0.3f, 0.5f}, {0.0f, 0.3f, 0.5f},
                                         {-0.25f, 0.3f, 0.5f}, black, -1, 2);
  (void)first;
  RayTracer tracer(f.scene);
  SignViewParams p;
  p.width = p.height = 32;
  p.settings.spp = 1;
  const Vec3 eye{0, 0, 3};
  const Camera cam = observerCamera(eye, f.sign, 32, 32, p.up, p.sign_fill);
  SignMasks open = signMasks(cam, f.sign, p.masks);
  SignMasks blocked = open;
  applyOcclusion(blocked, cam, tracer, f.sign);
  EXPECT_GT(blocked.occluded_sign_pixels, open.sign_pixels / 3);
  EXPECT_LT(blocked.occluded_sign_pixels, open.sign_pixels * 2 / 3);
  EXPECT_EQ(blocked.sign_pixels + blocked.occluded_sign_pixels, open.sign_pixels);
  // The remaining sign pixels all see the sign: the contrast is unchanged by the obstruction.
  const SignView v = renderSignView(f.scene, tracer, f.sign, eye, p);
  ASSERT_TRUE(v.contrast.valid);
  EXPECT_NEAR(v.contrast.l_sign, 25, 0.03);
}

// In a purely absorbing medium (albedo 0) nothing scatters light into a camera ray, so L = τ L_s
// exactly and the veiling luminance L − τ L_s is zero. The smoke here exists only at the study's
// time (clear at t = 0, σ_t = 0.6 /m at t = 10 s): the surfaces' own luminance L_s must be traced in
// the smoke at that time; traced in the clear air of t = 0 (lit without attenuation) it would be
// several times too bright and the veil strongly negative (−3.3 cd/m² on the sign's 0.62 here, where
// the Monte Carlo noise of both estimates leaves ~4 %).
TEST(SignView, VeilingIsZeroInAbsorbingSmokeAtTheStudyTime) {
  Scene s = smokeRoomKeyframed(8, {0.0f, 10.0f}, {1e-4f, 0.6f}, /*albedo=*/0.0f);
  s.object_names = {"room", "SIGN"};
  const uint32_t white = addMaterial(s, 0.9f, "white");
  s.addQuad({1.5f, 1.0f, 0.01f}, {2.5f, 1.0f, 0.01f}, {2.5f, 1.6f, 0.01f}, {1.5f, 1.6f, 0.01f}, white, -1, 1);
  const SignSurface sign = signSurfaceFromScene(s, "SIGN");
  RayTracer tracer(s);
  SignViewParams p;
  p.width = p.height = 48;
  p.settings.spp = 256;
  p.settings.time = 10.0f;
  p.veiling = true;
  p.veiling_samples = 256;
  const SignView v = renderSignView(s, tracer, sign, {2.0f, 1.3f, 2.5f}, p);
  ASSERT_TRUE(v.contrast.valid) << v.contrast.reason;
  ASSERT_TRUE(v.veiling.computed);
  EXPECT_LT(v.veiling.transmittance, 0.5);  // the smoke of t = 10 s is on the sight line (e^(-0.6·2.5) = 0.22)
  EXPECT_GT(v.veiling.transmittance, 0.1);
  EXPECT_NEAR(v.veiling.veil_sign, 0.0, 0.1 * v.contrast.l_sign) << "L_sign " << v.contrast.l_sign;
  EXPECT_NEAR(v.veiling.veil_bg, 0.0, 0.1 * v.contrast.l_bg) << "L_bg " << v.contrast.l_bg;
}


// ---- Monte Carlo noise and the decision (docs/visibility-rendered.md, "Monte Carlo error") ----

namespace noise {

// The bundled FDS corridor (scenes/fds-corridor), smoke from FDS's PLOT3D dumps.
const Scene& corridor() {
  static const Scene s = loadScene(std::string(SMOKEVIS_SOURCE_DIR) + "/scenes/fds-corridor/scene.json");
  return s;
}

// Path-averaged extinction K̄ (1/m) from `a` to `b` at time t (midpoint rule, 2 cm steps).
double pathExtinction(const Scene& s, const Vec3& a, const Vec3& b, float t) {
  const int n = std::max(1, int(length(b - a) / 0.02f));
  double k = 0;
  for (int i = 0; i < n; ++i) {
    const Vec3 p = a + (b - a) * ((float(i) + 0.5f) / float(n));
    for (const auto& m : s.media) k += m->referenceExtinction(p, t);
  }
  return k / n;
}

}  // namespace noise

// The exit sign over the door of the bundled corridor, seen at t = 120 s from 3, 5 and 7 m down the
// route: the smoke between is optically very thick (K̄ d ≥ 20 is checked, e^{-20} ≈ 2e-9 of the
// sign's light gets through; the classic rule says lost). Whatever the seed, the rendered metric
// must not call it visible: the view is no signal, indeterminate or not visible.
TEST(SignViewNoise, SignBehindVeryThickSmokeIsNeverVisible) {
  const Scene& s = noise::corridor();
  RayTracer tracer(s);
  const SignSurface sign = signSurfaceFromScene(s, "exit_sign");
  SignViewParams p;
  p.width = p.height = 32;
  p.up = s.camera.up;
  p.settings.spp = 16;  // 4 renders of 4 spp: cheap and noisy on purpose
  p.settings.time = 120.0f;
  int face_value_visible = 0, views = 0;
  for (const float x : {3.0f, 5.0f, 7.0f}) {
    const Vec3 eye{x, 1.0f, 1.8f};
    const double kd = noise::pathExtinction(s, eye, sign.centroid, 120.0f) * length(sign.centroid - eye);
    ASSERT_GE(kd, 20.0) << "x = " << x << ": the smoke is not as thick as this test assumes";
    for (uint64_t seed = 1; seed <= 6; ++seed) {
      p.settings.seed = seed;
      const SignView v = renderSignView(s, tracer, sign, eye, p);
      const RenderedContrast& c = v.contrast;
      SCOPED_TRACE("x = " + std::to_string(x) + ", seed " + std::to_string(seed) + ": " + decisionName(c.decision) +
                   ", C = " + std::to_string(c.contrast) + " ± " + std::to_string(c.contrast_stderr) + ", " + c.reason);
      EXPECT_FALSE(c.visible);
      EXPECT_NE(c.decision, RenderedDecision::Visible);
      VisibilityRow row;
      row.distance_m = length(sign.centroid - eye);
      row.k_mean = kd / row.distance_m;
      fillRenderedColumns(row, v);
      EXPECT_FALSE(row.rendered_visible);
      EXPECT_NE(row.rendered_decision, "visible");
      EXPECT_LT(row.rendered_visibility_m, row.distance_m);  // the Jin-equivalent distance agrees
      ++views;
      face_value_visible += c.valid && std::fabs(c.contrast) >= c.threshold;  // the rule before
    }
  }
  std::printf("  thick smoke: %d of %d views had |C| >= threshold at face value; none decided visible\n",
              face_value_visible, views);
}

// The same sign in clear air (the corridor's medium removed), from 2 and 6 m: clearly visible
// (an emitting 200 cd/m² sign against lit walls), for every seed, with a standard error > 0 (the
// surround is lit by sampled luminaires, so it is noisy) far below |C|.
TEST(SignViewNoise, ClearlyVisibleSignInClearAirIsVisible) {
  Scene s = noise::corridor();
  s.media.clear();
  RayTracer tracer(s);
  const SignSurface sign = signSurfaceFromScene(s, "exit_sign");
  SignViewParams p;
  p.width = p.height = 32;
  p.up = s.camera.up;
  p.settings.spp = 16;
  for (const float x : {4.0f, 8.0f})
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      p.settings.seed = seed;
      const SignView v = renderSignView(s, tracer, sign, {x, 1.0f, 1.8f}, p);
      const RenderedContrast& c = v.contrast;
      SCOPED_TRACE("x = " + std::to_string(x) + ", seed " + std::to_string(seed) + ": C = " +
                   std::to_string(c.contrast) + " ± " + std::to_string(c.contrast_stderr) + ", " + c.reason);
      EXPECT_EQ(c.decision, RenderedDecision::Visible);
      EXPECT_TRUE(c.visible);
      EXPECT_EQ(c.renders, 4);
      EXPECT_GT(c.contrast_stderr, 0.0);
      EXPECT_LT(c.decision_z * c.contrast_stderr, 0.2 * std::fabs(c.contrast));
    }
}

// The standard error against the spread of independent estimates: a black target in the volume
// white furnace (tests/validation/visibility_furnace.h), where the surround is exactly L_e and the
// target's airlight is binomial noise (a path either scatters before the target, L_e, or reaches
// it, 0). 24 views with different seeds: the sample standard deviation of their contrasts is the
// true standard error (to ±15 % for 23 degrees of freedom at one sigma); the views' reported σ_C
// must match it. Each of the two estimates behind σ_C is checked too.
TEST(SignViewNoise, StandardErrorMatchesTheSpreadOfIndependentRenders) {
  FurnaceScene f = furnaceScene(6.0f, 100.0, 0.5f, 0.1f, 0.0);
  RayTracer tracer(f.scene);
  SignViewParams p;
  p.width = p.height = 24;
  p.occlusion = false;
  p.settings.spp = 16;
  const int n = 24;
  std::vector<double> c, se, se_pix, se_ren;
  for (int i = 0; i < n; ++i) {
    p.settings.seed = uint64_t(100 + i);
    const SignView v = renderSignView(f.scene, tracer, f.target, {0, 0, 2.0f}, p);
    ASSERT_TRUE(v.contrast.valid) << v.contrast.reason;
    c.push_back(v.contrast.contrast);
    se.push_back(v.contrast.contrast_stderr);
    se_pix.push_back(v.contrast.contrast_stderr_pixels);
    se_ren.push_back(v.contrast.contrast_stderr_renders);
  }
  auto mean = [](const std::vector<double>& x) {
    double m = 0;
    for (double v : x) m += v / double(x.size());
    return m;
  };
  auto rms = [](const std::vector<double>& x) {
    double m = 0;
    for (double v : x) m += v * v / double(x.size());
    return std::sqrt(m);
  };
  const double cm = mean(c);
  double var = 0;
  for (double v : c) var += (v - cm) * (v - cm) / (n - 1);
  const double spread = std::sqrt(var);
  std::printf("  furnace: C = %.4f, spread of %d views %.5f; reported sigma_C rms %.5f (pixels %.5f, renders %.5f)\n",
              cm, n, spread, rms(se), rms(se_pix), rms(se_ren));
  EXPECT_NEAR(cm, -std::exp(-0.5 * 2.0), 0.05 * std::exp(-1.0));  // and it is the right contrast
  // Pixel-based estimate: many degrees of freedom, unbiased for independent pixels.
  EXPECT_NEAR(rms(se_pix) / spread, 1.0, 0.35);
  // Render-based: 3 degrees of freedom per view, unbiased in the mean square.
  EXPECT_NEAR(rms(se_ren) / spread, 1.0, 0.35);
  // The reported one is the larger of the two: conservative, but not by much.
  EXPECT_GT(rms(se) / spread, 0.75);
  EXPECT_LT(rms(se) / spread, 1.6);
  // And it covers: |C_i − mean| < 2 σ_i for most views (≈ 95 % if σ is right).
  int inside = 0;
  for (int i = 0; i < n; ++i) inside += std::fabs(c[size_t(i)] - cm) < 2 * se[size_t(i)];
  EXPECT_GE(inside, n * 3 / 4);
}

}  // namespace
}  // namespace smokevis
