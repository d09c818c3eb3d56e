#include "core/lights.h"

#include "core/scene.h"

namespace smokevis {

namespace {
inline double smoothstep(double a, double b, double x) {
  if (a >= b) return x >= b ? 1.0 : 0.0;
  const double t = std::clamp((x - a) / (b - a), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}
}  // namespace

double candelaToward(const Light& light, const Vec3& dir) {
  if (light.ies) return light.ies->candelaAt(light.frame.toLocal(dir));
  double cd = light.intensity_cd;
  if (light.kind == LightKind::Spot && light.cos_outer > -1.0f) {
    const double c = -dot(dir, light.frame.z);  // cosine to the photometric axis (-frame.z)
    cd *= smoothstep(light.cos_outer, std::max(light.cos_inner, light.cos_outer), c);
  }
  return cd;
}

double luminousFluxOfPointLight(const Light& light) {
  if (light.ies) {
    if (light.ies->total_lumens > 0) return light.ies->total_lumens;
    return 4.0 * kPi * light.ies->maxCandela();
  }
  if (light.kind == LightKind::Spot && light.cos_outer > -1.0f) {
    // Cone with smoothstep falloff: integral of smoothstep over cos from cos_outer to cos_inner is
    // half the width (symmetric ramp), so flux = 2 pi I (1 - (cos_outer + cos_inner) / 2).
    const double ci = std::max(light.cos_inner, light.cos_outer), co = light.cos_outer;
    return 2.0 * kPi * light.intensity_cd * (1.0 - 0.5 * (ci + co));
  }
  return 4.0 * kPi * light.intensity_cd;
}

double luminousFlux(const Light& light, const TriangleMesh& mesh, float scene_radius) {
  // Photometric scale of the spectrum; a spectrum with no visible part (pure IR/UV) is weighted by
  // its radiometric power at 683 lm/W so that it is still sampled.
  double s = photometric(light.spectrum);
  if (!(s > 0)) s = kLuminousEfficacy * radiometric(light.spectrum);
  if (!(s > 0)) return 0.0;
  switch (light.kind) {
    case LightKind::Point:
    case LightKind::Spot:
      return luminousFluxOfPointLight(light) * s;  // spectrum is normalised to 1 cd, so s == 1
    case LightKind::Directional:
      return s * kPi * double(scene_radius) * double(scene_radius);
    case LightKind::Area: {
      double a = 0;
      for (uint32_t i = 0; i < light.tri_count; ++i) a += mesh.area(light.tri_begin + i);
      return s * kPi * a * (light.two_sided ? 2.0 : 1.0);
    }
  }
  return 0.0;
}

}  // namespace smokevis
