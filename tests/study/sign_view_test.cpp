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
#include "tests/common/test_scenes.h"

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

}  // namespace
}  // namespace smokevis
