#include "core/image_compare.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace smokevis {

ErrorStats compareValues(const std::vector<float>& x, const std::vector<float>& r) {
  ErrorStats s;
  const size_t n = std::min(x.size(), r.size());
  if (n == 0) return s;
  double mean_r = 0;
  for (size_t i = 0; i < n; ++i) mean_r += std::isfinite(r[i]) ? std::fabs(r[i]) : 0.0;
  mean_r /= double(n);
  const double eps = mean_r > 0 ? 1e-3 * mean_r : 1e-30;
  const double thresholds[3] = {0.01, 0.05, 0.10};
  double se = 0, sr = 0, sum_rel = 0;
  std::array<size_t, 3> over{};
  for (size_t i = 0; i < n; ++i) {
    const double ri = r[i];
    double rel, abs_err;
    if (!std::isfinite(x[i])) {
      ++s.nonfinite;
      abs_err = std::fabs(ri);
      rel = 1.0;
    } else {
      abs_err = std::fabs(double(x[i]) - ri);
      rel = abs_err / std::max(std::fabs(ri), eps);
    }
    se += abs_err * abs_err;
    sr += ri * ri;
    sum_rel += rel;
    s.max_abs_error = std::max(s.max_abs_error, abs_err);
    s.max_rel_error = std::max(s.max_rel_error, rel);
    for (int k = 0; k < 3; ++k) over[k] += rel > thresholds[k] ? 1 : 0;
  }
  s.rel_rmse = sr > 0 ? std::sqrt(se / sr) : (se > 0 ? INFINITY : 0.0);
  s.mean_rel_error = sum_rel / double(n);
  for (int k = 0; k < 3; ++k) s.fraction_over[k] = double(over[k]) / double(n);
  return s;
}

ImageComparison compareImages(const Image& a, const Image& b, const std::string& file_a, const std::string& file_b) {
  if (a.width != b.width || a.height != b.height)
    throw InputError(file_a, "", "image is " + std::to_string(a.width) + "x" + std::to_string(a.height) + " but " +
                                     (file_b.empty() ? std::string("the reference") : file_b) + " is " +
                                     std::to_string(b.width) + "x" + std::to_string(b.height) +
                                     "; compare images of the same size");
  ImageComparison c;
  c.width = a.width;
  c.height = a.height;
  c.luminance = compareValues(luminanceOf(a), luminanceOf(b));
  const size_t n = a.pixels.size();
  std::vector<float> x(n), r(n);
  for (int band = 0; band < kSpectrumBands; ++band) {
    for (size_t i = 0; i < n; ++i) {
      x[i] = a.pixels[i][band];
      r[i] = b.pixels[i][band];
    }
    c.bands[band] = compareValues(x, r);
  }
  return c;
}

double luminanceRelRMSE(const Image& a, const Image& reference) {
  return compareValues(luminanceOf(a), luminanceOf(reference)).rel_rmse;
}

static nlohmann::json statsJson(const ErrorStats& s) {
  return {{"rel_rmse", s.rel_rmse},
          {"mean_rel_error", s.mean_rel_error},
          {"max_abs_error", s.max_abs_error},
          {"max_rel_error", s.max_rel_error},
          {"fraction_over_1pct", s.fraction_over[0]},
          {"fraction_over_5pct", s.fraction_over[1]},
          {"fraction_over_10pct", s.fraction_over[2]},
          {"nonfinite", s.nonfinite}};
}

nlohmann::json toJson(const ImageComparison& c) {
  nlohmann::json bands = nlohmann::json::array();
  for (int b = 0; b < kSpectrumBands; ++b) {
    nlohmann::json j = statsJson(c.bands[b]);
    j["nm"] = bandCenter(b);
    bands.push_back(j);
  }
  return {{"width", c.width}, {"height", c.height}, {"luminance", statsJson(c.luminance)}, {"bands", bands}};
}

double luminanceRelRMSE(const Image& a, const Image& reference, const std::vector<uint8_t>& skip) {
  const std::vector<float> ya = luminanceOf(a), yr = luminanceOf(reference);
  std::vector<float> x, r;
  for (size_t i = 0; i < ya.size() && i < yr.size(); ++i)
    if (i >= skip.size() || !skip[i]) {
      x.push_back(ya[i]);
      r.push_back(yr[i]);
    }
  return compareValues(x, r).rel_rmse;
}

double luminanceBias(const Image& a, const Image& reference, const std::vector<uint8_t>& skip) {
  double sx = 0, sr = 0;
  for (size_t i = 0; i < a.pixels.size() && i < reference.pixels.size(); ++i) {
    if (i < skip.size() && skip[i]) continue;
    sx += photometric(a.pixels[i]);
    sr += photometric(reference.pixels[i]);
  }
  return sx / std::max(sr, 1e-30) - 1.0;
}

}  // namespace smokevis
