#pragma once
// Scenes with media for the volume-cache tests.
#include <memory>

#include <vector>

#include <openvdb/openvdb.h>

#include "../common/test_scenes.h"
#include "core/media.h"

namespace smokevis::testing {

// White furnace: a closed box [0,s]^3 whose six black walls all emit luminance `cd_m2`, filled with a
// non-absorbing medium (albedo 1) of extinction sigma_t: the radiance is L_e everywhere.
inline Scene furnaceBox(float s, float sigma_t, double cd_m2, int res) {
  Scene sc;
  const uint32_t black = addMaterial(sc, 0.0f, "black");
  const float a = 0, b = s;
  addAreaLightQuad(sc, {a, a, a}, {b, a, a}, {b, b, a}, {a, b, a}, cd_m2, black);  // z = 0, normal +z
  addAreaLightQuad(sc, {a, a, b}, {a, b, b}, {b, b, b}, {b, a, b}, cd_m2, black);  // z = s, normal -z
  addAreaLightQuad(sc, {a, a, a}, {a, a, b}, {b, a, b}, {b, a, a}, cd_m2, black);  // y = 0, normal +y
  addAreaLightQuad(sc, {a, b, a}, {b, b, a}, {b, b, b}, {a, b, b}, cd_m2, black);  // y = s, normal -y
  addAreaLightQuad(sc, {a, a, a}, {a, b, a}, {a, b, b}, {a, a, b}, cd_m2, black);  // x = 0, normal +x
  addAreaLightQuad(sc, {b, a, a}, {b, a, b}, {b, b, b}, {b, b, a}, cd_m2, black);  // x = s, normal -x
  Bounds3 box;
  box.expand({0, 0, 0});
  box.expand({s, s, s});
  auto m = Medium::homogeneousBox("furnace", box, sigma_t);
  m->setAlbedo(Spectrum(1.0f));
  sc.media.push_back(m);
  sc.camera.position = {0.5f * s, 0.5f * s, 0.9f * s};
  sc.camera.look_at = {0.5f * s, 0.5f * s, 0.0f};
  sc.camera.vfov_degrees = 70;
  sc.camera.width = sc.camera.height = res;
  return sc;
}

// A closed room with black walls and a point light in a homogeneous isotropic medium: the image is
// the medium's in-scattered light alone (single + multiple scattering). The medium fills the room
// below 2.2 m, the light hangs above it: a point light inside a medium gives NEE at scattering
// vertices infinite variance (the integral of 1/d^4 over a ball diverges), so no converged reference.
inline Scene mediumRoomBlack(int res, float sigma_t = 0.45f, float albedo = 0.5f, float rho = 0.0f) {
  Scene sc;
  const uint32_t wall = addMaterial(sc, rho, "wall");
  addClosedBox(sc, {0, 0, 0}, {4, 3, 4}, wall);
  addPointLight(sc, {3.3f, 2.7f, 3.3f}, 300.0);  // above and behind the camera, out of view
  Bounds3 box;
  box.expand({0, 0, 0});
  box.expand({4, 2.2f, 4});  // clear air above 2.2 m, where the light is (bounded NEE variance)
  auto m = Medium::homogeneousBox("haze", box, sigma_t);
  m->setAlbedo(Spectrum(albedo));
  sc.media.push_back(m);
  sc.camera.position = {3.6f, 1.5f, 3.6f};
  sc.camera.look_at = {1.0f, 1.3f, 0.8f};
  sc.camera.vfov_degrees = 60;
  sc.camera.width = sc.camera.height = res;
  return sc;
}

// mediumRoomBlack's room (grey walls, lamp in clear air above the smoke) with heterogeneous smoke
// below 2.2 m whose uniform extinction at keyframe time times[k] is sigma[k] (a VDB grid of 0.25 m
// voxels; core/media.h blends keyframes linearly): smoke that thickens over a fire's time-line.
inline MediumKeyframe uniformSmokeKeyframe(float sigma, float time) {
  openvdb::initialize();
  auto grid = openvdb::FloatGrid::create(0.0f);
  const double voxel = 0.25;
  auto xf = openvdb::math::Transform::createLinearTransform(voxel);
  xf->postTranslate(openvdb::Vec3d(0.5 * voxel));
  grid->setTransform(xf);
  grid->setName("extinction");
  auto acc = grid->getAccessor();
  for (int k = 0; k < 16; ++k)
    for (int j = 0; j < 9; ++j)
      for (int i = 0; i < 16; ++i) acc.setValue(openvdb::Coord(i, j, k), sigma);
  MediumKeyframe kf;
  kf.time = time;
  kf.grid = grid;
  kf.source = "test smoke t=" + std::to_string(time);
  return kf;
}
inline Scene smokeRoomKeyframed(int res, const std::vector<float>& times, const std::vector<float>& sigma,
                                float albedo = 0.5f, float rho = 0.5f) {
  Scene sc;
  const uint32_t wall = addMaterial(sc, rho, "wall");
  addClosedBox(sc, {0, 0, 0}, {4, 3, 4}, wall);
  addPointLight(sc, {3.3f, 2.7f, 3.3f}, 300.0);
  Bounds3 box;
  box.expand({0, 0, 0});
  box.expand({4, 2.2f, 4});
  auto m = Medium::heterogeneous("smoke", DensityQuantity::Extinction, box);
  for (size_t k = 0; k < times.size(); ++k) m->addKeyframe(uniformSmokeKeyframe(sigma[k], times[k]));
  m->setAlbedo(Spectrum(albedo));
  sc.media.push_back(m);
  sc.camera.position = {3.6f, 1.5f, 3.6f};
  sc.camera.look_at = {1.0f, 1.3f, 0.8f};
  sc.camera.vfov_degrees = 60;
  sc.camera.width = sc.camera.height = res;
  return sc;
}

}  // namespace smokevis::testing
