#pragma once
// The scene: one triangle soup (all objects, in metres, world space after transforms), Lambertian
// materials, lights, camera, participating media. Built by core/scene_loader.h from JSON, or in code
// by tests.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/lights.h"
#include "core/spectrum.h"
#include "core/vecmath.h"

namespace smokevis {

struct Material {
  std::string name;
  Spectrum reflectance;  // Lambertian albedo per band, in [0,1]
};

struct Triangle {
  uint32_t v[3];
};

struct TriangleMesh {
  std::vector<Vec3> positions;
  std::vector<Triangle> triangles;
  std::vector<uint32_t> material;  // per triangle, index into Scene::materials
  std::vector<int32_t> light;      // per triangle, index into Scene::lights (area light) or -1
  std::vector<uint32_t> object;    // per triangle, index into Scene::object_names

  Vec3 geometricNormal(uint32_t tri) const {  // unnormalised (p1 - p0) x (p2 - p0)
    const Triangle& t = triangles[tri];
    return cross(positions[t.v[1]] - positions[t.v[0]], positions[t.v[2]] - positions[t.v[0]]);
  }
  float area(uint32_t tri) const { return 0.5f * length(geometricNormal(tri)); }
};

class Medium;  // core/media.h

// Scene coordinates (vertices, lights, cameras, signs, routes) lie within this many metres of the
// origin: beyond it a float no longer resolves centimetres, and Embree's ray setup aborts.
inline constexpr double kMaxSceneCoordinate = 1e7;

struct Scene {
  std::string file;  // the JSON it came from ("" if built in code)
  std::string name;
  // Length unit of the scene JSON in metres (1 for "m", 0.001 for "mm"). Everything in the Scene is
  // already in metres; this is for readers of later sections (e.g. "media") that parse positions.
  double units_to_metres = 1.0;
  TriangleMesh mesh;
  std::vector<std::string> object_names;
  std::vector<Material> materials;
  std::vector<Light> lights;
  Camera camera;
  std::vector<std::shared_ptr<Medium>> media;

  // Adds a triangle list to the mesh; returns the first triangle index.
  uint32_t addTriangles(const std::vector<Vec3>& positions, const std::vector<Triangle>& tris,
                        uint32_t material, int32_t light, uint32_t object) {
    const uint32_t base = uint32_t(mesh.positions.size());
    const uint32_t first = uint32_t(mesh.triangles.size());
    mesh.positions.insert(mesh.positions.end(), positions.begin(), positions.end());
    for (Triangle t : tris) {
      for (auto& i : t.v) i += base;
      mesh.triangles.push_back(t);
      mesh.material.push_back(material);
      mesh.light.push_back(light);
      mesh.object.push_back(object);
    }
    return first;
  }
  // Adds a planar quad p0,p1,p2,p3 (counter-clockwise seen from the front) as two triangles.
  uint32_t addQuad(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& p3, uint32_t material,
                   int32_t light = -1, uint32_t object = 0) {
    return addTriangles({p0, p1, p2, p3}, {Triangle{{0, 1, 2}}, Triangle{{0, 2, 3}}}, material, light, object);
  }
  Bounds3 bounds() const {
    Bounds3 b;
    for (const Vec3& p : mesh.positions) b.expand(p);
    return b;
  }
};

}  // namespace smokevis
