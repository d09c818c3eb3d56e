#pragma once
// Image metrics shared by the tests that compare a cache's render with the converged path tracer.
#include <algorithm>
#include <cmath>

#include "core/film.h"
#include "core/image_compare.h"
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

}  // namespace smokevis::testing
