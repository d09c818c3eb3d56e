// Scenes built in code for the benchmarks (bench/cache_vs_error.cpp, bench/cache_lookup_cost.cpp):
// "spot" (hard shadows and a strong secondary source), "office" (12 lights, ~45 000 triangles) and
// "haze" (a homogeneous medium in a black room). Header-only: every bench/*.cpp is its own program.
#pragma once

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "core/media.h"
#include "core/scene.h"
#include "core/spectrum.h"

namespace smokevis::bench {

// Room [0,X] x [0,Y] x [0,Z] (y up), inward faces: the floor of material `floor`, the rest `walls`.
inline void addRoom(Scene& s, float X, float Y, float Z, uint32_t floor, uint32_t walls) {
  s.addQuad({0, 0, 0}, {0, 0, Z}, {X, 0, Z}, {X, 0, 0}, floor);  // floor +y
  s.addQuad({0, Y, 0}, {X, Y, 0}, {X, Y, Z}, {0, Y, Z}, walls);  // ceiling -y
  s.addQuad({0, 0, 0}, {X, 0, 0}, {X, Y, 0}, {0, Y, 0}, walls);  // back wall z=0 (+z)
  s.addQuad({0, 0, Z}, {0, Y, Z}, {X, Y, Z}, {X, 0, Z}, walls);  // front z=Z (-z)
  s.addQuad({0, 0, 0}, {0, Y, 0}, {0, Y, Z}, {0, 0, Z}, walls);  // left x=0 (+x)
  s.addQuad({X, 0, 0}, {X, 0, Z}, {X, Y, Z}, {X, Y, 0}, walls);  // right x=X (-x)
}

// A square size x size view from `position` towards `look_at`, y up.
inline void setCamera(Scene& s, const Vec3& position, const Vec3& look_at, float vfov_degrees, int size) {
  s.camera.position = position;
  s.camera.look_at = look_at;
  s.camera.up = {0, 1, 0};
  s.camera.vfov_degrees = vfov_degrees;
  s.camera.width = s.camera.height = size;
}

// A light of `cd` candela with the spectrum of illuminant A (normalised to 1 cd per unit).
inline Light illuminantALight(LightKind kind, const std::string& name, const Vec3& position, double cd) {
  Light l;
  l.kind = kind;
  l.name = name;
  const Spectrum a = illuminantA();
  l.spectrum = a * float(1.0 / photometric(a));
  l.position = position;
  l.intensity_cd = cd;
  return l;
}

inline Scene spotScene(int size) {
  Scene s;
  s.materials.push_back(Material{"white", Spectrum(0.8f)});
  s.materials.push_back(Material{"grey", Spectrum(0.5f)});
  addRoom(s, 6, 3, 4, 1, 0);  // 6 x 3 x 4 m; the back wall z = 0 is the lit wall
  // A box in front of the wall: casts a hard shadow on it and on the floor.
  const float bx0 = 2.4f, bx1 = 3.4f, bz0 = 0.8f, bz1 = 1.4f, bh = 1.2f;
  s.addQuad({bx0, bh, bz0}, {bx0, bh, bz1}, {bx1, bh, bz1}, {bx1, bh, bz0}, 1);  // top
  s.addQuad({bx0, 0, bz1}, {bx1, 0, bz1}, {bx1, bh, bz1}, {bx0, bh, bz1}, 1);   // front (+z)
  s.addQuad({bx0, 0, bz0}, {bx0, bh, bz0}, {bx1, bh, bz0}, {bx1, 0, bz0}, 1);   // back (-z)
  s.addQuad({bx0, 0, bz0}, {bx0, 0, bz1}, {bx0, bh, bz1}, {bx0, bh, bz0}, 1);   // left (-x)
  s.addQuad({bx1, 0, bz0}, {bx1, bh, bz0}, {bx1, bh, bz1}, {bx1, 0, bz1}, 1);   // right (+x)
  Light l = illuminantALight(LightKind::Spot, "spot", {3.0f, 2.2f, 3.6f}, 3000.0);
  // Photometric axis -frame.z points at the wall behind the box.
  const Vec3 target{2.9f, 0.9f, 0.0f};
  l.frame = Frame::fromZ(normalize(l.position - target));
  l.cos_inner = std::cos(18.0f * kPi / 180.0f);
  l.cos_outer = std::cos(24.0f * kPi / 180.0f);
  s.lights.push_back(l);
  setCamera(s, {3.0f, 1.6f, 3.9f}, {2.9f, 1.0f, 0.0f}, 70, size);
  s.name = "spot-wall";
  return s;
}

// Axis-aligned box [lo, hi] with outward faces.
inline void addBox(Scene& s, const Vec3& lo, const Vec3& hi, uint32_t m) {
  const float x0 = lo.x, y0 = lo.y, z0 = lo.z, x1 = hi.x, y1 = hi.y, z1 = hi.z;
  s.addQuad({x0, y1, z0}, {x0, y1, z1}, {x1, y1, z1}, {x1, y1, z0}, m);  // +y
  s.addQuad({x0, y0, z0}, {x1, y0, z0}, {x1, y0, z1}, {x0, y0, z1}, m);  // -y
  s.addQuad({x0, y0, z1}, {x1, y0, z1}, {x1, y1, z1}, {x0, y1, z1}, m);  // +z
  s.addQuad({x0, y0, z0}, {x0, y1, z0}, {x1, y1, z0}, {x1, y0, z0}, m);  // -z
  s.addQuad({x0, y0, z0}, {x0, y0, z1}, {x0, y1, z1}, {x0, y1, z0}, m);  // -x
  s.addQuad({x1, y0, z0}, {x1, y1, z0}, {x1, y1, z1}, {x1, y0, z1}, m);  // +x
}

// UV sphere of rings x segments quads, triangles wound outward.
inline void addSphere(Scene& s, const Vec3& c, float r, int rings, int segments, uint32_t m) {
  std::vector<Vec3> v;
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j <= segments; ++j) {
      const float th = kPi * float(i) / float(rings), ph = 2 * kPi * float(j) / float(segments);
      v.push_back(c + Vec3{r * std::sin(th) * std::cos(ph), r * std::cos(th), r * std::sin(th) * std::sin(ph)});
    }
  std::vector<Triangle> t;
  auto tri = [&](uint32_t a, uint32_t b, uint32_t d) {
    const Vec3 ng = cross(v[b] - v[a], v[d] - v[a]);
    if (lengthSquared(ng) == 0) return;  // the poles' degenerate halves
    if (dot(ng, v[a] + v[b] + v[d] - 3.0f * c) < 0) std::swap(b, d);
    t.push_back(Triangle{{a, b, d}});
  };
  const uint32_t W = uint32_t(segments + 1);
  for (uint32_t i = 0; i < uint32_t(rings); ++i)
    for (uint32_t j = 0; j < uint32_t(segments); ++j) {
      tri(i * W + j, (i + 1) * W + j, (i + 1) * W + j + 1);
      tri(i * W + j, (i + 1) * W + j + 1, i * W + j + 1);
    }
  s.addTriangles(v, t, m, -1, 0);
}

// Scene "office" (issue 4: many lights, many triangles): an open-plan office 8 x 3 x 6 m lit by 12
// ceiling panels (0.6 x 0.6 m, 1500 lm each, Lambertian, illuminant A), six desks on legs in two
// rows, a 5 m bookshelf of 5 shelves full of books along the left wall and six round stools
// (finely tessellated spheres): ~45 000 triangles, where a ray cast costs more than in the
// 36-triangle boxes and a per-pixel light sample (MDIC / HMDIC) sees one panel of twelve.
inline Scene officeScene(int size) {
  Scene s;
  s.materials.push_back(Material{"wall", Spectrum(0.7f)});
  s.materials.push_back(Material{"floor", Spectrum(0.3f)});
  s.materials.push_back(Material{"wood", Spectrum(0.5f)});
  s.materials.push_back(Material{"book", Spectrum(0.4f)});
  s.materials.push_back(Material{"panel", Spectrum(0.8f)});
  const float X = 8, Y = 3, Z = 6;
  addRoom(s, X, Y, Z, 1, 0);
  const Spectrum a = illuminantA();
  const float panel = 0.6f, lv = float(1500.0 / (double(kPi) * panel * panel));  // cd/m^2, one-sided
  for (float px : {1.0f, 3.0f, 5.0f, 7.0f})
    for (float pz : {1.0f, 3.0f, 5.0f}) {
      Light l;
      l.kind = LightKind::Area;
      l.name = "panel";
      const float x0 = px - panel / 2, x1 = px + panel / 2, z0 = pz - panel / 2, z1 = pz + panel / 2, y = Y - 0.01f;
      l.tri_begin = s.addQuad({x0, y, z0}, {x1, y, z0}, {x1, y, z1}, {x0, y, z1}, 4, int32_t(s.lights.size()));
      l.tri_count = 2;
      l.area = panel * panel;
      l.spectrum = a * float(lv / photometric(a));
      s.lights.push_back(l);
    }
  for (float dx : {2.2f, 4.4f, 6.6f})  // desks 1.6 x 0.8 m, top at 0.75 m
    for (float dz : {1.8f, 4.2f}) {
      addBox(s, {dx - 0.8f, 0.72f, dz - 0.4f}, {dx + 0.8f, 0.75f, dz + 0.4f}, 2);
      for (float lx : {dx - 0.75f, dx + 0.7f})
        for (float lz : {dz - 0.35f, dz + 0.3f}) addBox(s, {lx, 0, lz}, {lx + 0.05f, 0.72f, lz + 0.05f}, 2);
      addSphere(s, {dx, 0.25f, dz + 0.75f}, 0.25f, 48, 96, 2);
    }
  addBox(s, {0.0f, 0.0f, 0.5f}, {0.02f, 2.0f, 5.5f}, 2);  // the shelf's back, then 6 boards
  for (int k = 0; k <= 5; ++k) addBox(s, {0.02f, 0.4f * float(k), 0.5f}, {0.35f, 0.4f * float(k) + 0.02f, 5.5f}, 2);
  uint32_t h = 12345;
  auto next = [&] { return (h = h * 1664525u + 1013904223u) >> 8; };
  for (int k = 0; k < 5; ++k)
    for (float z = 0.52f; z < 5.45f;) {  // books 2-5 cm thick, 24-36 cm tall, 20-30 cm deep
      const float w = 0.02f + 0.03f * float(next() % 1000) / 1000, bh = 0.24f + 0.12f * float(next() % 1000) / 1000,
                  d = 0.2f + 0.1f * float(next() % 1000) / 1000, y0 = 0.4f * float(k) + 0.02f;
      if (z + w > 5.48f) break;
      addBox(s, {0.03f, y0, z}, {0.03f + d, y0 + bh, z + w}, 3);
      z += w + 0.002f;
    }
  setCamera(s, {7.6f, 1.7f, 5.6f}, {2.0f, 0.7f, 1.5f}, 65, size);
  s.name = "office";
  return s;
}

// A closed 4 x 3 x 4 m room with black walls (the image is the medium's in-scattering alone, so
// the error is the volume records'), a 300 cd point light at (3.3, 2.7, 3.3) in clear air above a
// homogeneous isotropic medium filling the room below 2.2 m, sigma_t = 0.45 1/m, albedo 0.5:
// sigma_s = sigma_a = 0.225 1/m (tests/cache/volume_test_scenes.h mediumRoomBlack).
inline Scene hazeScene(int size) {
  Scene s;
  s.materials.push_back(Material{"black", Spectrum(0.0f)});
  const float X = 4, Z = 4;
  addRoom(s, X, 3, Z, 0, 0);
  s.lights.push_back(illuminantALight(LightKind::Point, "point", {3.3f, 2.7f, 3.3f}, 300.0));
  Bounds3 box;
  box.expand({0, 0, 0});
  box.expand({X, 2.2f, Z});
  auto m = Medium::homogeneousBox("haze", box, 0.45f);
  m->setAlbedo(Spectrum(0.5f));
  s.media.push_back(m);
  setCamera(s, {3.6f, 1.5f, 3.6f}, {1.0f, 1.3f, 0.8f}, 60, size);
  s.name = "haze-room";
  return s;
}

}  // namespace smokevis::bench
