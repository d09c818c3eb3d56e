#pragma once
// Error metrics of a test image A against a reference B (same size), on luminance Y (cd/m^2) and
// per spectral band. Definitions (x = test, r = reference, sums over pixels):
//   relRMSE            = sqrt( sum (x - r)^2 / sum r^2 )          (RMSE relative to the reference's
//                                                                    RMS; 0 = identical)
//   meanRelError       = mean_i |x_i - r_i| / max(r_i, eps)         eps = 1e-3 * mean(r): dark pixels
//                                                                    do not blow up the mean
//   maxAbsError        = max_i |x_i - r_i|;  maxRelError = max_i |x_i - r_i| / max(r_i, eps)
//   fractionOver[k]    = fraction of pixels whose relative error exceeds 1 %, 5 %, 10 %
// Non-finite pixels in A count as errors of 100 % (and are counted in nonfinite).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/film.h"
#include "core/spectrum.h"

namespace smokevis {

struct ErrorStats {
  double rel_rmse = 0;
  double mean_rel_error = 0;
  double max_abs_error = 0;
  double max_rel_error = 0;
  std::array<double, 3> fraction_over{};  // > 1 %, > 5 %, > 10 %
  size_t nonfinite = 0;
};

// Metrics of values x against reference r (same length).
ErrorStats compareValues(const std::vector<float>& x, const std::vector<float>& r);

struct ImageComparison {
  ErrorStats luminance;
  std::array<ErrorStats, kSpectrumBands> bands;
  int width = 0, height = 0;
};

// Throws InputError (naming `file_a` / `file_b`) when sizes differ.
ImageComparison compareImages(const Image& a, const Image& b, const std::string& file_a = "",
                              const std::string& file_b = "");
// Luminance relRMSE alone (the benchmarks' convergence measure).
double luminanceRelRMSE(const Image& a, const Image& reference);
// The same over the pixels whose `skip` entry is 0 (e.g. away from emitters, the caches'
// benchmarks), and the mean luminance bias there, sum x / sum r - 1.
double luminanceRelRMSE(const Image& a, const Image& reference, const std::vector<uint8_t>& skip);
double luminanceBias(const Image& a, const Image& reference, const std::vector<uint8_t>& skip);
nlohmann::json toJson(const ImageComparison& c);

}  // namespace smokevis
