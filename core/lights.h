#pragma once
// Light sources. One plain struct with a kind tag (no virtual calls in hot loops).
//
//  Point / Spot:  I(omega, lambda) = spectrum(lambda) * candela(omega_local)   [W sr^-1 nm^-1]
//                 `spectrum` is normalised so that photometric(spectrum) == 1, i.e. it is the
//                 spectral intensity of 1 cd; candela() comes from the IES profile (isotropic
//                 `intensity_cd` when there is none) and, for spots without IES, a smooth cone
//                 falloff between cos_inner and cos_outer.
//  Directional:   spectral irradiance on a plane normal to the beam [W m^-2 nm^-1] = `spectrum`;
//                 `direction` is where the light travels.
//  Area:          emissive triangles of the scene mesh [tri_begin, tri_begin + tri_count) with
//                 spectral radiance `spectrum` [W m^-2 sr^-1 nm^-1], Lambertian, one-sided (front
//                 side = the triangle's geometric normal) unless two_sided.
#include <cstdint>
#include <memory>
#include <string>

#include "core/ies.h"
#include "core/spectrum.h"
#include "core/vecmath.h"

namespace smokevis {

struct TriangleMesh;  // core/scene.h

enum class LightKind : uint8_t { Point, Spot, Directional, Area };

struct Light {
  LightKind kind = LightKind::Point;
  std::string name;
  Spectrum spectrum;
  // Point / spot
  Vec3 position;
  Frame frame;  // luminaire frame: frame.z = -nadir (so the photometric axis points along -frame.z)
  std::shared_ptr<const IesProfile> ies;
  double intensity_cd = 1.0;  // used when ies is null
  float cos_inner = -1.0f, cos_outer = -1.0f;  // spot cone (cosines of half-angles); -1 = none
  // Directional
  Vec3 direction{0, -1, 0};
  // Area
  uint32_t tri_begin = 0, tri_count = 0;
  float area = 0;
  bool two_sided = false;
};

// --- evaluation (core/lights.cpp) -------------------------------------------------------------
// Luminous intensity in cd of a point/spot light towards world direction `dir` (unit, pointing away
// from the light): IES candela (local frame: -z nadir, +x = C0) or intensity_cd, times the spot's
// cone falloff (smoothstep between cos_outer and cos_inner about the axis -frame.z) when there is no
// IES profile.
double candelaToward(const Light& light, const Vec3& dir);
// Spectral intensity (W sr^-1 nm^-1) of a point/spot light towards `dir` = spectrum * candela.
inline Spectrum intensityToward(const Light& light, const Vec3& dir) {
  return light.spectrum * float(candelaToward(light, dir));
}
// Total luminous intensity integrated over the sphere, lm (point/spot: integral of candela over
// solid angle; IES: the profile's total lumens).
double luminousFluxOfPointLight(const Light& light);
// Emitted luminous flux (lm) of a light, used for power-proportional light selection. Directional
// lights: illuminance times the area of a disc of the scene's bounding radius.
double luminousFlux(const Light& light, const TriangleMesh& mesh, float scene_radius);
// Emitted radiance of an area light seen from direction `wo` (unit, from the surface towards the
// viewer) at a triangle with unit geometric normal ng: spectrum on the front side (or both sides if
// two_sided), zero behind.
inline Spectrum areaRadiance(const Light& light, const Vec3& ng, const Vec3& wo) {
  const float c = dot(ng, wo);
  return (c > 0.0f || (light.two_sided && c < 0.0f)) ? light.spectrum : Spectrum(0.0f);
}

}  // namespace smokevis
