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

  // Primary ray through film position (px, py) in pixels, (0,0) top-left, y down.
  Ray generateRay(float px, float py) const {
    const Frame f = Frame::fromZY(look_at - position, up);
    const float t = std::tan(0.5f * vfov_degrees * kPi / 180.0f);
    const float aspect = float(width) / float(height);
    const float sx = (2.0f * px / float(width) - 1.0f) * t * aspect;
    const float sy = (1.0f - 2.0f * py / float(height)) * t;
    // Frame x = up x forward points to the camera's left in a right-handed frame; image x grows right.
    return Ray{position, normalize(f.z - f.x * sx + f.y * sy)};
  }
};

}  // namespace smokevis
