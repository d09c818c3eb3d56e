#pragma once
// Image metrics shared by the tests that compare a cache's render with the converged path tracer.
#include <algorithm>
#include <cmath>

#include <cstdint>
#include <vector>

#include "core/film.h"
#include "core/geometry.h"
#include "core/image_compare.h"
#include "core/scene.h"
#include "core/spectrum.h"

namespace smokevis::testing {

inline double meanLuminance(const Image& img) {
  double s = 0;
  for (const auto& p : img.pixels) s += photometric(p);
  return s / double(std::max<size_t>(img.pixels.size(), 1));
}

// Luminance relRMSE normalised by the reference's energy, sqrt(sum (a - r)^2 / sum r^2) (defined on
// black reference pixels, unlike a per-pixel relative error): core/image_compare.h's.
inline double relRmseLuminance(const Image& a, const Image& ref) { return luminanceRelRMSE(a, ref); }

// 1 for the pixels within 2 pixels of a pixel whose centre ray sees an emitter: their error is the
// camera samples' antialiasing of the emitter's edge, the same for every method.
inline std::vector<uint8_t> nearEmitterMask(const Scene& s, const RayTracer& tracer) {
  const int W = s.camera.width, H = s.camera.height;
  std::vector<uint8_t> near(size_t(W) * H, 0);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      SurfaceHit h;
      if (!tracer.intersect(s.camera.generateRay(x + 0.5f, y + 0.5f), &h) || h.light < 0) continue;
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx)
          if (x + dx >= 0 && y + dy >= 0 && x + dx < W && y + dy < H) near[size_t(y + dy) * W + x + dx] = 1;
    }
  return near;
}

// Over the pixels not in `skip`: mean luminance bias sum a / sum r - 1 and luminance relRMSE.
inline void maskedBiasAndRmse(const Image& a, const Image& ref, const std::vector<uint8_t>& skip, double* bias,
                              double* rmse) {
  double sx = 0, sr = 0, num = 0, den = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) {
    if (skip[i]) continue;
    const double x = photometric(a.pixels[i]), r = photometric(ref.pixels[i]);
    sx += x, sr += r, num += (x - r) * (x - r), den += r * r;
  }
  *bias = sx / sr - 1.0;
  *rmse = std::sqrt(num / den);
}

}  // namespace smokevis::testing
