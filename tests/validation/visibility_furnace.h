#pragma once
// Shared scene for the rendered-visibility validations (Koschmieder and Jin): a black-walled
// enclosure [-h, h]³ whose inner faces all emit luminance L_e, filled with a homogeneous,
// non-absorbing (albedo 1), isotropically scattering medium of extinction K. This is the volume
// "white furnace" (literature.md §4.2): the radiance is L_e everywhere and in every direction, so
// the in-scattered radiance is uniform and the airlight along a path of length d is exactly
// L_e (1 − e^(−K d)). A target at the origin facing +z is seen from eye (0, y_eye, d).
#include <memory>

#include "core/media.h"
#include "study/sign_view.h"
#include "tests/common/test_scenes.h"

namespace smokevis::testing {

struct FurnaceScene {
  Scene scene;
  SignSurface target;
};

// target_luminance <= 0: a black, non-emitting target; otherwise an emitting sign of that luminance.
// The target is a square of side `size` (m) at the origin facing +z, scene object "target".
inline FurnaceScene furnaceScene(float h, double le, float K, float size, double target_luminance) {
  FurnaceScene f;
  Scene& s = f.scene;
  s.object_names = {"enclosure", "target"};
  const uint32_t black = addMaterial(s, 0.0f, "black");
  addEmittingEnclosure(s, h, le, black);
  const float r = 0.5f * size;
  if (target_luminance > 0) {
    const int32_t id = addAreaLightQuad(s, {-r, -r, 0}, {r, -r, 0}, {r, r, 0}, {-r, r, 0}, target_luminance, black);
    for (uint32_t t = s.lights[id].tri_begin; t < s.lights[id].tri_begin + 2; ++t) s.mesh.object[t] = 1;
    // Same spectrum shape as the walls (photometricSpectrum with D65), so the contrast is the same
    // in every band.
  } else {
    s.addQuad({-r, -r, 0}, {r, -r, 0}, {r, r, 0}, {-r, r, 0}, black, -1, 1);
  }
  auto m = Medium::homogeneousBox("smoke", Bounds3{{-h, -h, -h}, {h, h, h}}, K);
  m->setAlbedo(Spectrum(1.0f));
  s.media.push_back(m);
  f.target = signSurfaceFromScene(s, "target");
  return f;
}

}  // namespace smokevis::testing
