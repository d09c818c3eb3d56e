// `smokevis compare A.exr B.exr`: errors of A against the reference B (core/image_compare.h).
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>

#include "client/cli_util.h"
#include "client/commands.h"
#include "core/film.h"
#include "core/image_compare.h"

namespace smokevis::client {
namespace {
struct CompareOptions {
  std::string a, b;
  bool json = false;
  std::string error_png;
  double error_range = 0.2;
};

// Per-pixel signed relative luminance error (x - r) / max(r, eps), eps = 1e-3 mean(r) as
// meanRelError: red = too bright, blue = too dark, white = exact, saturating at +-range.
void writeErrorPng(const Image& a, const Image& b, double range, const std::string& path) {
  double mean = 0;
  for (const Spectrum& s : b.pixels) mean += photometric(s);
  mean /= std::max<size_t>(1, b.pixels.size());
  const double eps = std::max(1e-3 * mean, 1e-30);
  std::vector<unsigned char> rgb(a.pixels.size() * 3);
  for (size_t i = 0; i < a.pixels.size(); ++i) {
    const double x = photometric(a.pixels[i]), r = photometric(b.pixels[i]);
    double e = std::isfinite(x) ? (x - r) / std::max(r, eps) / range : 1.0;
    e = std::min(1.0, std::max(-1.0, e));
    const auto fade = (unsigned char)std::lround(255.0 * (1.0 - std::fabs(e)));
    rgb[3 * i] = e < 0 ? fade : 255;
    rgb[3 * i + 1] = fade;
    rgb[3 * i + 2] = e > 0 ? fade : 255;
  }
  writePngRgb8(rgb, a.width, a.height, path);
}

void printStats(const char* what, const ErrorStats& s) {
  std::cout << std::left << std::setw(12) << what << std::right << std::fixed << std::setprecision(5) << std::setw(10)
            << s.rel_rmse << std::setw(10) << s.mean_rel_error << std::setw(12) << std::setprecision(4)
            << std::scientific << s.max_abs_error << std::fixed << std::setprecision(4) << std::setw(9)
            << s.fraction_over[0] << std::setw(9) << s.fraction_over[1] << std::setw(9) << s.fraction_over[2] << "\n";
}

const CommandRegistration reg(30, [](CLI::App& app) {
  auto o = std::make_shared<CompareOptions>();
  auto* cmd = app.add_subcommand("compare", "Error of image A against reference B: relative RMSE, mean relative error, "
                                            "max error, fraction of pixels over 1/5/10 %, on luminance and per band");
  cmd->add_option("a", o->a, "Test image (spectral EXR)")->required()->check(CLI::ExistingFile);
  cmd->add_option("b", o->b, "Reference image (spectral EXR)")->required()->check(CLI::ExistingFile);
  cmd->add_flag("--json", o->json, "Print JSON instead of a table");
  cmd->add_option("--error-png", o->error_png,
                  "Write the per-pixel signed relative luminance error as a PNG (red: A too bright, blue: too dark)");
  cmd->add_option("--error-range", o->error_range, "Relative error at which --error-png saturates")
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 1e6));
  cmd->callback([o] {
    requireWritableOutput(o->error_png, "--error-png");
    const Image a = readSpectralExr(o->a), b = readSpectralExr(o->b);
    const ImageComparison c = compareImages(a, b, o->a, o->b);
    if (!o->error_png.empty()) writeErrorPng(a, b, o->error_range, o->error_png);
    if (o->json) {
      nlohmann::json j = toJson(c);
      j["test"] = o->a;
      j["reference"] = o->b;
      std::cout << j.dump(2) << "\n";
      return;
    }
    std::cout << o->a << " vs reference " << o->b << " (" << c.width << "x" << c.height << ")\n";
    std::cout << "quantity       relRMSE  meanRel      maxAbs     >1%      >5%     >10%\n";
    printStats("luminance", c.luminance);
    for (int band = 0; band < kSpectrumBands; band += 1) {
      const std::string name = std::to_string(int(bandCenter(band))) + " nm";
      printStats(name.c_str(), c.bands[band]);
    }
  });
});
}  // namespace
}  // namespace smokevis::client
