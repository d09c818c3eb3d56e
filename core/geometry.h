#pragma once
// Embree 3 ray casting over the scene's triangle mesh (static, robust build), and a principled
// self-intersection offset: Waechter & Binder, "A Fast and Robust Method for Avoiding
// Self-Intersection" (Ray Tracing Gems, ch. 6, 2019), which scales with the magnitude of the
// coordinates, so geometry far from the origin (site coordinates of 1e5 m) still works.
//
// Conventions: every ray leaving a surface starts at offsetRayOrigin(p, n) with n the unit geometric
// normal flipped to the side the ray leaves (spawnRay / spawnRayTo do this); hit points are
// re-computed from the barycentrics (not o + t d), which keeps their error at a few ULPs of |p|, the
// error the offset is designed for.
#include <cstdint>
#include <vector>

#include "core/scene.h"
#include "core/vecmath.h"

namespace smokevis {

struct SurfaceHit {
  float t = 0;
  Vec3 p;          // hit point (barycentric interpolation of the triangle's vertices)
  Vec3 ng;         // unit geometric normal of the triangle (not flipped towards the ray)
  uint32_t tri = 0;
  uint32_t material = 0;
  int32_t light = -1;  // area light index or -1
  float u = 0, v = 0;  // barycentrics of vertices 1 and 2
};

// Origin offset from surface point p along the unit normal n (pass n facing the side the new ray
// leaves from). Waechter & Binder: move each coordinate by int_scale * n_i ULPs (integer
// reinterpretation of the float, sign-aware), int_scale = 256; near the origin (|p_i| < 1/32),
// where ULPs vanish, add float_scale * n_i instead, float_scale = 1/65536.
Vec3 offsetRayOrigin(const Vec3& p, const Vec3& n);

// A ray leaving surface point p (unit geometric normal ng, either orientation) in direction d:
// the origin is offset to the side d points to.
inline Ray spawnRay(const Vec3& p, const Vec3& ng, const Vec3& d) {
  return Ray{offsetRayOrigin(p, dot(ng, d) >= 0.0f ? ng : -ng), d, kInfinity};
}
// The offset origin for a segment from p (normal ng) towards `target`.
inline Vec3 spawnOriginTowards(const Vec3& p, const Vec3& ng, const Vec3& target) {
  return offsetRayOrigin(p, dot(ng, target - p) >= 0.0f ? ng : -ng);
}

class RayTracer {
 public:
  explicit RayTracer(const Scene& scene);
  ~RayTracer();
  RayTracer(const RayTracer&) = delete;
  RayTracer& operator=(const RayTracer&) = delete;

  // Closest hit with t in [0, ray.tmax]. ray.d need not be normalised (t is in units of |d|).
  bool intersect(const Ray& ray, SurfaceHit* hit) const;
  // Any hit with t in [0, ray.tmax].
  bool occluded(const Ray& ray) const;
  // Segment visibility between two points with their offsets already applied (true = nothing in
  // between). A point light's position needs no offset.
  bool visible(const Vec3& from, const Vec3& to) const;
  const Scene& scene() const { return scene_; }
  // The scene's bounding sphere (for directional lights and scene-scale defaults).
  Vec3 boundsCenter() const { return center_; }
  float boundsRadius() const { return radius_; }
  // The raw Embree scene (RTCScene), for benchmarks comparing against bare rtcIntersect1.
  void* embreeScene() const { return rtc_scene_; }
  // Benchmarks: record every ray cast (closest-hit and occlusion) into `log` (nullptr = stop).
  // Not thread-safe: record from a single-threaded render only.
  struct RecordedRay {
    Ray ray;
    bool occlusion;
  };
  void setRecorder(std::vector<RecordedRay>* log) const { recorder_ = log; }

 private:
  const Scene& scene_;
  void* device_ = nullptr;  // RTCDevice
  void* rtc_scene_ = nullptr;  // RTCScene
  Vec3 center_;
  float radius_ = 0;
  std::vector<Vec3> unit_normals_;  // per triangle, SurfaceHit::ng (computed once, not per hit)
  mutable std::vector<RecordedRay>* recorder_ = nullptr;
};

}  // namespace smokevis
