#pragma once
// Embree 3 ray casting over the scene's triangle mesh (static, robust build), and a principled
// self-intersection offset: Waechter & Binder, "A Fast and Robust Method for Avoiding
// Self-Intersection" (Ray Tracing Gems, ch. 6, 2019), which scales with the magnitude of the
// coordinates, so geometry far from the origin (site coordinates of 1e5 m) still works.
#include <cstdint>

#include "core/scene.h"
#include "core/vecmath.h"

namespace smokevis {

struct SurfaceHit {
  float t = 0;
  Vec3 p;          // hit point
  Vec3 ng;         // unit geometric normal of the triangle (not flipped towards the ray)
  uint32_t tri = 0;
  uint32_t material = 0;
  int32_t light = -1;  // area light index or -1
};

// Origin offset from surface point p along the unit normal n (pass n facing the side the new ray
// leaves from).
Vec3 offsetRayOrigin(const Vec3& p, const Vec3& n);

class RayTracer {
 public:
  explicit RayTracer(const Scene& scene);
  ~RayTracer();
  RayTracer(const RayTracer&) = delete;
  RayTracer& operator=(const RayTracer&) = delete;

  // Closest hit with t in (0, ray.tmax).
  bool intersect(const Ray& ray, SurfaceHit* hit) const;
  // Any hit with t in (0, ray.tmax).
  bool occluded(const Ray& ray) const;
  // Segment visibility between two surface/volume points with their offsets already applied.
  bool visible(const Vec3& from, const Vec3& to) const;
  const Scene& scene() const { return scene_; }

 private:
  const Scene& scene_;
  void* device_ = nullptr;  // RTCDevice
  void* rtc_scene_ = nullptr;  // RTCScene
};

}  // namespace smokevis
