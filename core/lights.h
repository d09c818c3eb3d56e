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

}  // namespace smokevis
