// Projection and mask geometry on a synthetic camera; Weber contrast math.
#include "study/visibility_rendered.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/error.h"

namespace smokevis {
namespace {

// A camera at the origin looking down +z, 90° vertical field of view, square image: a point at
// (x, y, 1) lands at film ((1 - x) / 2 · W, (1 - y) / 2 · H) (image x grows to the camera's right,
// which is -x for Frame::fromZY with up = +y, forward = +z).
Camera testCamera(int w = 64, int h = 64) {
  Camera c;
  c.position = {0, 0, 0};
  c.look_at = {0, 0, 1};
  c.up = {0, 1, 0};
  c.vfov_degrees = 90.0f;
  c.width = w;
  c.height = h;
  return c;
}

TEST(VisibilityRendered, ProjectionInvertsGenerateRay) {
  Camera c = testCamera(80, 40);
  c.position = {1, 2, 3};
  c.look_at = {4, 1, -2};
  c.vfov_degrees = 35;
  for (float px : {0.5f, 10.25f, 40.0f, 79.5f})
    for (float py : {0.5f, 20.0f, 39.5f}) {
      const Ray r = c.generateRay(px, py);
      Vec2 f;
      float depth = 0;
      ASSERT_TRUE(projectToFilm(c, r.at(7.0f), &f, &depth));
      EXPECT_NEAR(f.x, px, 1e-3);
      EXPECT_NEAR(f.y, py, 1e-3);
      EXPECT_GT(depth, 0);
    }
  Vec2 f;
  EXPECT_FALSE(projectToFilm(c, c.position - (c.look_at - c.position), &f));
}

TEST(VisibilityRendered, SquareSignMasks) {
  const Camera c = testCamera();
  // A 0.5 × 0.5 m square at z = 1 centred on the axis: 16 × 16 pixels in the middle of a 64² image.
  const SignSurface s = signSurfaceFromQuad({-0.25f, -0.25f, 1}, {0.25f, -0.25f, 1}, {0.25f, 0.25f, 1},
                                            {-0.25f, 0.25f, 1});
  EXPECT_NEAR(s.area, 0.25f, 1e-6);
  EXPECT_NEAR(std::fabs(s.normal.z), 1.0f, 1e-6);
  MaskParams p;
  p.sign_erode_px = 0.5f;
  p.gap_px = 1.0f;
  p.annulus_width_px = 4.0f;
  const SignMasks m = signMasks(c, s, p);
  ASSERT_TRUE(m.in_front);
  EXPECT_FALSE(m.cut_by_frame);
  EXPECT_NEAR(m.projected_area_px, 256.0f, 1e-2);
  // The outline runs along pixel borders 24 and 40: pixel centres 24.5 .. 39.5 are >= 0.5 inside.
  EXPECT_EQ(m.sign_pixels, 16 * 16);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const bool in = x >= 24 && x < 40 && y >= 24 && y < 40;
      if (in) {
        EXPECT_EQ(m.at(x, y), MaskLabel::Sign) << x << "," << y;
      }
    }
  // Surround: centres 1..5 px outside the square (distance to the square, not to its edges' lines).
  int expect = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const float qx = x + 0.5f, qy = y + 0.5f;
      const float dx = std::max({24.0f - qx, qx - 40.0f, 0.0f}), dy = std::max({24.0f - qy, qy - 40.0f, 0.0f});
      const float d = std::sqrt(dx * dx + dy * dy);
      const bool outside = dx > 0 || dy > 0;
      const bool sur = outside && d >= 1.0f && d <= 5.0f;
      expect += sur;
      EXPECT_EQ(m.at(x, y) == MaskLabel::Surround, sur) << x << "," << y;
    }
  EXPECT_EQ(m.surround_pixels, expect);
  // The shared diagonal of the two triangles is not an edge: no pixel along it is dropped.
  EXPECT_EQ(m.at(31, 31), MaskLabel::Sign);
  EXPECT_EQ(m.at(32, 32), MaskLabel::Sign);
}

TEST(VisibilityRendered, ErosionDropsMixedEdgePixels) {
  const Camera c = testCamera();
  // Shifted by a third of a pixel: the edge columns straddle the outline and must not be sign.
  const float px = 1.0f / 32.0f;  // one pixel at z = 1 (half-height 1 m = 32 px)
  const float o = px / 3;
  const SignSurface s = signSurfaceFromQuad({-0.25f + o, -0.25f + o, 1}, {0.25f + o, -0.25f + o, 1},
                                            {0.25f + o, 0.25f + o, 1}, {-0.25f + o, 0.25f + o, 1});
  const SignMasks m = signMasks(c, s);
  EXPECT_EQ(m.sign_pixels, 15 * 15);
  // Relative annulus: 0.5 · sqrt(256) = 8 px.
  EXPECT_NEAR(m.annulus_width_px, 8.0f, 1e-3);
}

TEST(VisibilityRendered, SignBehindObserverAndCutByFrame) {
  const Camera c = testCamera();
  const SignSurface behind = signSurfaceFromQuad({-0.25f, -0.25f, -1}, {0.25f, -0.25f, -1}, {0.25f, 0.25f, -1},
                                                 {-0.25f, 0.25f, -1});
  const SignMasks m = signMasks(c, behind);
  EXPECT_FALSE(m.in_front);
  EXPECT_EQ(m.sign_pixels, 0);
  const RenderedContrast rc = renderedContrast(std::vector<float>(64 * 64, 1.0f), m);
  EXPECT_FALSE(rc.valid);
  EXPECT_FALSE(rc.visible);
  EXPECT_EQ(rc.reason, "sign behind the observer");

  const SignSurface edge = signSurfaceFromQuad({0.8f, -0.1f, 1}, {1.2f, -0.1f, 1}, {1.2f, 0.1f, 1}, {0.8f, 0.1f, 1});
  const SignMasks e = signMasks(c, edge);
  EXPECT_TRUE(e.in_front);
  EXPECT_TRUE(e.cut_by_frame);
  EXPECT_GT(e.sign_pixels, 0);
}

TEST(VisibilityRendered, SignFromSceneObject) {
  Scene scene;
  scene.object_names = {"wall", "EXIT-1"};
  scene.materials.push_back({"white", Spectrum(0.8f)});
  scene.addQuad({-5, -5, 3}, {5, -5, 3}, {5, 5, 3}, {-5, 5, 3}, 0, -1, 0);
  scene.addQuad({-0.2f, -0.1f, 2.99f}, {0.2f, -0.1f, 2.99f}, {0.2f, 0.1f, 2.99f}, {-0.2f, 0.1f, 2.99f}, 0, -1, 1);
  const SignSurface s = signSurfaceFromScene(scene, "EXIT-1", "/signs/0/object");
  EXPECT_EQ(s.object_index, 1u);
  EXPECT_EQ(s.triangleCount(), 2);
  EXPECT_NEAR(s.area, 0.08f, 1e-6);
  EXPECT_NEAR(s.centroid.z, 2.99f, 1e-6);
  try {
    signSurfaceFromScene(scene, "EXIT-2", "/signs/1/object");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "/signs/1/object");
    EXPECT_NE(std::string(e.what()).find("EXIT-1"), std::string::npos);  // lists what exists
  }
}

TEST(VisibilityRendered, ObserverCameraFramesTheSign) {
  const SignSurface s = signSurfaceFromQuad({4, 1.9f, -0.15f}, {4, 1.9f, 0.15f}, {4, 2.1f, 0.15f}, {4, 2.1f, -0.15f});
  for (float d : {1.0f, 3.0f, 20.0f}) {
    const Vec3 eye{4 - d, 1.6f, 0.3f};
    const Camera c = observerCamera(eye, s, 48, 32, {0, 1, 0}, 0.4f);
    Vec2 f;
    float lo_x = 1e9, hi_x = -1e9, lo_y = 1e9, hi_y = -1e9;
    for (const Vec3& v : s.vertices) {
      ASSERT_TRUE(projectToFilm(c, v, &f));
      lo_x = std::min(lo_x, f.x), hi_x = std::max(hi_x, f.x), lo_y = std::min(lo_y, f.y), hi_y = std::max(hi_y, f.y);
    }
    // Centred, the binding half-extent is 40 % of the half-image.
    EXPECT_NEAR(0.5f * (lo_x + hi_x), 24.0f, 1.5f);
    EXPECT_NEAR(0.5f * (lo_y + hi_y), 16.0f, 1.5f);
    const float fill = std::max((hi_x - lo_x) / 48.0f, (hi_y - lo_y) / 32.0f);
    EXPECT_NEAR(fill, 0.4f, 0.03f) << d;
    const SignMasks m = signMasks(c, s);
    EXPECT_FALSE(m.cut_by_frame) << d;
    EXPECT_GT(m.sign_pixels, 50);
    EXPECT_GT(m.surround_pixels, 100);
  }
  // Looking straight up the `up` axis still gives a valid camera.
  const Camera up = observerCamera({4, -3, 0}, s, 32, 32, {0, 1, 0});
  EXPECT_TRUE(std::isfinite(up.generateRay(16, 16).d.x));
}

TEST(VisibilityRendered, WeberContrastMath) {
  EXPECT_DOUBLE_EQ(weberContrast(150, 100), 0.5);
  EXPECT_DOUBLE_EQ(weberContrast(0, 100), -1.0);
  EXPECT_DOUBLE_EQ(weberContrast(2e-6, 0, 1e-6), 2.0);  // dark surround: floored, finite

  // Synthetic luminance image: sign pixels 120 ± 10 (alternating), surround 100 exactly.
  const Camera c = testCamera();
  const SignSurface s = signSurfaceFromQuad({-0.25f, -0.25f, 1}, {0.25f, -0.25f, 1}, {0.25f, 0.25f, 1},
                                            {-0.25f, 0.25f, 1});
  MaskParams mp;
  mp.annulus_width_px = 4;
  const SignMasks m = signMasks(c, s, mp);
  std::vector<float> lum(64 * 64, 50.0f);
  int k = 0;
  for (size_t i = 0; i < lum.size(); ++i) {
    if (m.label[i] == uint8_t(MaskLabel::Sign)) lum[i] = (k++ % 2) ? 130.0f : 110.0f;
    if (m.label[i] == uint8_t(MaskLabel::Surround)) lum[i] = 100.0f;
  }
  ContrastParams cp;
  cp.threshold = 0.05;
  RenderedContrast r = renderedContrast(lum, m, cp);
  ASSERT_TRUE(r.valid) << r.reason;
  EXPECT_NEAR(r.l_sign, 120.0, 1e-9);
  EXPECT_NEAR(r.l_bg, 100.0, 1e-9);
  EXPECT_NEAR(r.contrast, 0.2, 1e-9);
  EXPECT_TRUE(r.visible);
  // stderr of the sign mean: sample std (≈10) / sqrt(256), and C's = that / L_bg.
  EXPECT_NEAR(r.l_sign_stderr, 10.0 * std::sqrt(256.0 / 255.0) / 16.0, 1e-6);
  EXPECT_NEAR(r.contrast_stderr, r.l_sign_stderr / 100.0, 1e-9);
  // Just below the threshold (and negative contrast uses |C|).
  for (size_t i = 0; i < lum.size(); ++i)
    if (m.label[i] == uint8_t(MaskLabel::Sign)) lum[i] = 95.1f;
  r = renderedContrast(lum, m, cp);
  EXPECT_NEAR(r.contrast, -0.049, 1e-6);
  EXPECT_FALSE(r.visible);
  for (size_t i = 0; i < lum.size(); ++i)
    if (m.label[i] == uint8_t(MaskLabel::Sign)) lum[i] = 94.9f;
  EXPECT_TRUE(renderedContrast(lum, m, cp).visible);
  // A non-finite pixel is rejected, not averaged.
  lum[size_t(32) * 64 + 32] = NAN;
  r = renderedContrast(lum, m, cp);
  EXPECT_EQ(r.rejected_pixels, 1);
  EXPECT_NEAR(r.l_sign, 94.9, 1e-4);
  EXPECT_TRUE(std::isfinite(r.contrast));
}

TEST(VisibilityRendered, UnresolvedSign) {
  const Camera c = testCamera();
  const float q = 1.0f / 64.0f;  // half a pixel
  const SignSurface tiny = signSurfaceFromQuad({-q, -q, 1}, {q, -q, 1}, {q, q, 1}, {-q, q, 1});
  const SignMasks m = signMasks(c, tiny);
  const RenderedContrast r = renderedContrast(std::vector<float>(64 * 64, 1.0f), m);
  EXPECT_FALSE(r.valid);
  EXPECT_FALSE(r.visible);
  EXPECT_NE(r.reason.find("not resolved"), std::string::npos);
}

// ---- Monte Carlo error and the decision, on synthetic renders with known statistics ----

struct SyntheticView {
  SignMasks masks;
  std::vector<size_t> sign, surround;  // pixel indices
};
SyntheticView syntheticView() {
  SyntheticView v;
  MaskParams mp;
  mp.annulus_width_px = 4;
  v.masks = signMasks(testCamera(), signSurfaceFromQuad({-0.25f, -0.25f, 1}, {0.25f, -0.25f, 1}, {0.25f, 0.25f, 1},
                                                         {-0.25f, 0.25f, 1}),
                      mp);
  for (size_t i = 0; i < v.masks.label.size(); ++i) {
    if (v.masks.label[i] == uint8_t(MaskLabel::Sign)) v.sign.push_back(i);
    if (v.masks.label[i] == uint8_t(MaskLabel::Surround)) v.surround.push_back(i);
  }
  return v;
}

// Two renders; sign pixels 110 ± a, surround 100 exactly, so C = 0.1. `correlated`: every sign pixel
// is +a in render 0 and −a in render 1 (an error shared by the whole mask, as a cache record would
// make it); otherwise alternate pixels go the other way (independent-like, the mask means agree).
std::vector<std::vector<float>> twoRenders(const SyntheticView& v, float a, bool correlated) {
  std::vector<std::vector<float>> r(2, std::vector<float>(v.masks.label.size(), 50.0f));
  for (size_t j = 0; j < v.sign.size(); ++j) {
    const float e = (correlated || j % 2 == 0) ? a : -a;
    r[0][v.sign[j]] = 110.0f + e;
    r[1][v.sign[j]] = 110.0f - e;
  }
  for (size_t i : v.surround) r[0][i] = r[1][i] = 100.0f;
  return r;
}

TEST(VisibilityRenderedNoise, StandardErrorsFromIndependentRenders) {
  const SyntheticView v = syntheticView();
  const double n = double(v.sign.size());
  ASSERT_EQ(v.sign.size(), 256u);
  // Per pixel: 2 values 110 ± a, sample variance 2a², variance of the pixel mean a²; the mask mean's
  // variance a²/n. Correlated: the renders' own means are 110 ± a, so σ_ren(L_sign) = a.
  RenderedContrast c = renderedContrast(twoRenders(v, 2.0f, true), v.masks);
  ASSERT_TRUE(c.valid) << c.reason;
  EXPECT_EQ(c.renders, 2);
  EXPECT_NEAR(c.contrast, 0.1, 1e-9);
  EXPECT_NEAR(c.contrast_stderr_pixels, 2.0 / std::sqrt(n) / 100.0, 1e-9);
  EXPECT_NEAR(c.contrast_stderr_renders, 2.0 / 100.0, 1e-9);
  EXPECT_NEAR(c.contrast_stderr, 0.02, 1e-9);  // the larger
  EXPECT_NEAR(c.l_sign_stderr, 2.0, 1e-9);
  EXPECT_EQ(c.decision, RenderedDecision::Visible);  // 0.1 − 2 · 0.02 = 0.06 ≥ 0.05
  // Independent-like: the renders agree on the mean, only the pixel estimate sees the noise.
  c = renderedContrast(twoRenders(v, 2.0f, false), v.masks);
  EXPECT_NEAR(c.contrast_stderr_renders, 0.0, 1e-9);
  EXPECT_NEAR(c.contrast_stderr, 2.0 / std::sqrt(n) / 100.0, 1e-9);
  EXPECT_EQ(c.decision, RenderedDecision::Visible);
}

TEST(VisibilityRenderedNoise, DecisionNeedsTheThresholdClearedByZStandardErrors) {
  const SyntheticView v = syntheticView();
  ContrastParams cp;  // δ_c = 0.05, z = 2
  // C = 0.1, σ_C = a / 100: visible iff 0.1 − 2a/100 ≥ 0.05, i.e. a ≤ 2.5.
  RenderedContrast c = renderedContrast(twoRenders(v, 3.0f, true), v.masks, cp);
  EXPECT_NEAR(c.contrast_stderr, 0.03, 1e-6);
  EXPECT_EQ(c.decision, RenderedDecision::Indeterminate);
  EXPECT_FALSE(c.visible);  // within 2 σ of the threshold: not shown visible
  EXPECT_NE(c.reason.find("within 2 standard errors"), std::string::npos) << c.reason;
  cp.decision_z = 1.0;  // 0.1 − 0.03 ≥ 0.05
  EXPECT_EQ(renderedContrast(twoRenders(v, 3.0f, true), v.masks, cp).decision, RenderedDecision::Visible);
  cp.decision_z = 2.0;
  // Not visible needs |C| + 2σ < δ_c: surround 100, sign 101 ± 1 (C = 0.01, σ = 0.01) is; ± 2.5 is not.
  for (const float a : {1.0f, 2.5f}) {
    auto r = twoRenders(v, a, true);
    for (size_t i : v.sign) r[0][i] -= 9.0f, r[1][i] -= 9.0f;
    c = renderedContrast(r, v.masks, cp);
    EXPECT_NEAR(c.contrast, 0.01, 1e-6);
    EXPECT_EQ(c.decision, a < 2 ? RenderedDecision::NotVisible : RenderedDecision::Indeterminate) << a;
    EXPECT_FALSE(c.visible);
  }
  // Negative contrast decides on |C| alike: sign 80 ± 2 against 100 (C = −0.2, σ = 0.02).
  auto r = twoRenders(v, 2.0f, true);
  for (size_t i : v.sign) r[0][i] -= 30.0f, r[1][i] -= 30.0f;
  EXPECT_EQ(renderedContrast(r, v.masks, cp).decision, RenderedDecision::Visible);
  EXPECT_STREQ(decisionName(RenderedDecision::NotVisible), "not_visible");
  EXPECT_STREQ(decisionName(RenderedDecision::NoSignal), "no_signal");
}

// What fooled the metric before: views with no light, or light in a few pixels only.
TEST(VisibilityRenderedNoise, DarkViewsAreNeverVisible) {
  const SyntheticView v = syntheticView();
  const size_t np = v.masks.label.size();
  // All black, in every render: no signal (C would be 0 / floor − 1 ... = 0, and σ = 0).
  RenderedContrast c = renderedContrast(std::vector<std::vector<float>>(4, std::vector<float>(np, 0.0f)), v.masks);
  EXPECT_TRUE(c.valid);
  EXPECT_EQ(c.decision, RenderedDecision::NoSignal);
  EXPECT_FALSE(c.visible);
  // A sign of zeros against a surround where a few pixels found light, the same ones in every
  // render (so neither standard error sees any noise): C = −1 with σ = 0, which the face-value rule
  // called visible. The sign mask is dark: indeterminate.
  std::vector<std::vector<float>> r(4, std::vector<float>(np, 0.0f));
  for (auto& lum : r)
    for (size_t j = 0; j < v.surround.size(); j += 10) lum[v.surround[j]] = 0.5f;
  c = renderedContrast(r, v.masks);
  EXPECT_NEAR(c.contrast, -1.0, 1e-12);
  EXPECT_NEAR(c.contrast_stderr, 0.0, 1e-12);
  EXPECT_EQ(c.decision, RenderedDecision::Indeterminate);
  EXPECT_TRUE(c.dark_mask);
  EXPECT_FALSE(c.visible);
  EXPECT_NE(c.reason.find("sign mostly dark (0 %"), std::string::npos) << c.reason;
  // The mirror: a few lucky sign pixels against a black surround (C huge), and a lit sign against
  // a surround lit in only 40 % of its pixels.
  for (auto& lum : r) {
    std::fill(lum.begin(), lum.end(), 0.0f);
    for (size_t j = 0; j < v.sign.size(); j += 10) lum[v.sign[j]] = 0.5f;
  }
  EXPECT_EQ(renderedContrast(r, v.masks).decision, RenderedDecision::Indeterminate);
  for (auto& lum : r) {
    for (size_t i : v.sign) lum[i] = 100.0f;
    for (size_t j = 0; j < v.surround.size(); ++j) lum[v.surround[j]] = j % 5 < 2 ? 10.0f : 0.0f;
  }
  c = renderedContrast(r, v.masks);
  EXPECT_EQ(c.decision, RenderedDecision::Indeterminate);
  EXPECT_NEAR(c.lit_bg, 0.4, 0.01);
  EXPECT_NE(c.reason.find("surround mostly dark"), std::string::npos) << c.reason;
  // Lit in 60 %: decided on C (L_bg = 6, C = 100 / 6 − 1, σ = 0 here).
  for (auto& lum : r)
    for (size_t j = 0; j < v.surround.size(); ++j) lum[v.surround[j]] = j % 5 < 3 ? 10.0f : 0.0f;
  c = renderedContrast(r, v.masks);
  EXPECT_EQ(c.decision, RenderedDecision::Visible) << c.reason;
  // One render only: the pixel scatter stands in for the noise, the dark rules apply alike.
  EXPECT_EQ(renderedContrast(std::vector<float>(np, 0.0f), v.masks).decision, RenderedDecision::NoSignal);
  // A pixel that is non-finite in any render is left out of all of them.
  r = twoRenders(v, 2.0f, true);
  r[1][v.sign[3]] = NAN;
  c = renderedContrast(r, v.masks);
  EXPECT_EQ(c.rejected_pixels, 1);
  EXPECT_EQ(c.sign_pixels, 255);
  EXPECT_NEAR(c.contrast, 0.1, 1e-9);
}

TEST(VisibilityRendered, LuminanceMapIsPhotometric) {
  Image img(2, 1);
  img.at(0, 0) = Spectrum(0.01f);
  img.at(1, 0) = Spectrum(0.0f);
  const auto y = luminanceMap(img);
  EXPECT_NEAR(y[0], photometric(Spectrum(0.01f)), 1e-3);
  EXPECT_EQ(y[1], 0.0f);
}

}  // namespace
}  // namespace smokevis
