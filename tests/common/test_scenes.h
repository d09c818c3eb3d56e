#pragma once
// Scenes built in code for tests (no JSON needed).
#include <cstdint>

#include "core/scene.h"
#include "core/spectrum.h"

namespace smokevis::testing {

// A spectrum with photometric value `v` (shape of illuminant A, or D65).
inline Spectrum photometricSpectrum(double v, bool d65 = false) {
  Spectrum s = d65 ? illuminantD65() : illuminantA();
  return s * float(v / photometric(s));
}

inline uint32_t addMaterial(Scene& s, float rho, const char* name = "grey") {
  s.materials.push_back(Material{name, Spectrum(rho)});
  return uint32_t(s.materials.size() - 1);
}

inline int32_t addPointLight(Scene& s, const Vec3& p, double cd, LightKind kind = LightKind::Point) {
  Light l;
  l.kind = kind;
  l.name = "point";
  l.spectrum = photometricSpectrum(1.0);
  l.position = p;
  l.intensity_cd = cd;
  s.lights.push_back(l);
  return int32_t(s.lights.size() - 1);
}

// Emissive quad (front = (p1-p0)x(p2-p0)) of luminance `cd_m2`, reflectance 0.
inline int32_t addAreaLightQuad(Scene& s, const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& p3, double cd_m2,
                                uint32_t material) {
  Light l;
  l.kind = LightKind::Area;
  l.name = "area";
  l.spectrum = photometricSpectrum(cd_m2, true);
  const int32_t id = int32_t(s.lights.size());
  l.tri_begin = s.addQuad(p0, p1, p2, p3, material, id);
  l.tri_count = 2;
  l.area = s.mesh.area(l.tri_begin) + s.mesh.area(l.tri_begin + 1);
  s.lights.push_back(l);
  return id;
}

// Black-walled enclosure [-h, h]³ whose six inner faces emit luminance `le` (cd/m²).
inline void addEmittingEnclosure(Scene& s, float h, double le, uint32_t black) {
  const float a = -h, b = h;
  addAreaLightQuad(s, {a, a, a}, {b, a, a}, {b, b, a}, {a, b, a}, le, black);  // z = a, normal +z
  addAreaLightQuad(s, {a, a, b}, {a, b, b}, {b, b, b}, {b, a, b}, le, black);  // z = b, normal -z
  addAreaLightQuad(s, {a, a, a}, {a, a, b}, {b, a, b}, {b, a, a}, le, black);  // y = a, normal +y
  addAreaLightQuad(s, {a, b, a}, {b, b, a}, {b, b, b}, {a, b, b}, le, black);  // y = b, normal -y
  addAreaLightQuad(s, {a, a, a}, {a, b, a}, {a, b, b}, {a, a, b}, le, black);  // x = a, normal +x
  addAreaLightQuad(s, {b, a, a}, {b, a, b}, {b, b, b}, {b, b, a}, le, black);  // x = b, normal -x
}

// Axis-aligned box [lo, hi] with every face facing inwards, one material.
inline void addClosedBox(Scene& s, const Vec3& lo, const Vec3& hi, uint32_t material) {
  const float x0 = lo.x, y0 = lo.y, z0 = lo.z, x1 = hi.x, y1 = hi.y, z1 = hi.z;
  s.addQuad({x0, y0, z0}, {x1, y0, z0}, {x1, y1, z0}, {x0, y1, z0}, material);  // floor z0, normal +z
  s.addQuad({x0, y0, z1}, {x0, y1, z1}, {x1, y1, z1}, {x1, y0, z1}, material);  // ceiling z1, normal -z
  s.addQuad({x0, y0, z0}, {x0, y0, z1}, {x1, y0, z1}, {x1, y0, z0}, material);  // y0, normal +y
  s.addQuad({x0, y1, z0}, {x1, y1, z0}, {x1, y1, z1}, {x0, y1, z1}, material);  // y1, normal -y
  s.addQuad({x0, y0, z0}, {x0, y1, z0}, {x0, y1, z1}, {x0, y0, z1}, material);  // x0, normal +x
  s.addQuad({x1, y0, z0}, {x1, y0, z1}, {x1, y1, z1}, {x1, y1, z0}, material);  // x1, normal -x
}

// A small Cornell-like box: 1 m cube open at z = 1 towards the camera... closed here (camera
// inside), coloured walls, a ceiling area light, a point light; for determinism / robustness.
inline Scene smallCornellLikeBox(int width = 32, int height = 32) {
  Scene s;
  const uint32_t white = addMaterial(s, 0.75f, "white");
  s.materials.push_back(Material{"red", reflectanceFromRGB(0.7f, 0.1f, 0.1f)});
  const uint32_t red = uint32_t(s.materials.size() - 1);
  s.materials.push_back(Material{"green", reflectanceFromRGB(0.1f, 0.6f, 0.1f)});
  const uint32_t green = uint32_t(s.materials.size() - 1);
  const uint32_t black = addMaterial(s, 0.0f, "black");
  s.addQuad({0, 0, 0}, {0, 0, 1}, {1, 0, 1}, {1, 0, 0}, white);  // floor y=0, normal +y
  s.addQuad({0, 1, 0}, {1, 1, 0}, {1, 1, 1}, {0, 1, 1}, white);  // ceiling y=1, normal -y
  s.addQuad({0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, white);  // back z=0, normal +z
  s.addQuad({0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}, red);    // left x=0, normal +x
  s.addQuad({1, 0, 0}, {1, 0, 1}, {1, 1, 1}, {1, 1, 0}, green);  // right x=1, normal -x
  s.addQuad({0, 0, 1.5f}, {0, 1, 1.5f}, {1, 1, 1.5f}, {1, 0, 1.5f}, white);  // front wall behind the camera
  s.addQuad({0, 0, 1}, {0, 0, 1.5f}, {0, 1, 1.5f}, {0, 1, 1}, white);
  s.addQuad({1, 0, 1}, {1, 1, 1}, {1, 1, 1.5f}, {1, 0, 1.5f}, white);
  s.addQuad({0, 0, 1}, {1, 0, 1}, {1, 0, 1.5f}, {0, 0, 1.5f}, white);
  s.addQuad({0, 1, 1}, {0, 1, 1.5f}, {1, 1, 1.5f}, {1, 1, 1}, white);
  // A block on the floor.
  s.addQuad({0.3f, 0.3f, 0.3f}, {0.6f, 0.3f, 0.3f}, {0.6f, 0.3f, 0.6f}, {0.3f, 0.3f, 0.6f}, white);
  s.addQuad({0.3f, 0, 0.6f}, {0.6f, 0, 0.6f}, {0.6f, 0.3f, 0.6f}, {0.3f, 0.3f, 0.6f}, white);
  addAreaLightQuad(s, {0.4f, 0.999f, 0.4f}, {0.6f, 0.999f, 0.4f}, {0.6f, 0.999f, 0.6f}, {0.4f, 0.999f, 0.6f}, 5000.0,
                   black);
  addPointLight(s, {0.8f, 0.8f, 0.8f}, 2.0);
  s.camera.position = {0.5f, 0.5f, 1.4f};
  s.camera.look_at = {0.5f, 0.5f, 0.0f};
  s.camera.up = {0, 1, 0};
  s.camera.vfov_degrees = 60;
  s.camera.width = width;
  s.camera.height = height;
  return s;
}

}  // namespace smokevis::testing
