#pragma once
// Pinhole camera: position, look-at, up, vertical field of view, resolution.
#include "core/vecmath.h"

namespace smokevis {

struct Camera {
  Vec3 position{0, 0, 0};
  Vec3 look_at{0, 0, 1};
  Vec3 up{0, 1, 0};
  float vfov_degrees = 40.0f;
  int width = 256, height = 256;

  // What generateRay derives from the camera before it looks at the pixel (frame, tan(fov/2),
  // aspect): computed once per render by the pixel loops, the same numbers as per ray.
  struct RayBasis {
    Frame f;
    float t = 0, aspect = 1;
  };
  RayBasis rayBasis() const {
    return {Frame::fromZY(look_at - position, up), std::tan(0.5f * vfov_degrees * kPi / 180.0f),
            float(width) / float(height)};
  }
  // Primary ray through film position (px, py) in pixels, (0,0) top-left, y down.
  Ray generateRay(float px, float py) const { return generateRay(rayBasis(), px, py); }
  Ray generateRay(const RayBasis& b, float px, float py) const {
    const float sx = (2.0f * px / float(width) - 1.0f) * b.t * b.aspect;
    const float sy = (1.0f - 2.0f * py / float(height)) * b.t;
    // Frame x = up x forward points to the camera's left in a right-handed frame; image x grows right.
    return Ray{position, normalize(b.f.z - b.f.x * sx + b.f.y * sy)};
  }
};

}  // namespace smokevis
