// `smokevis compare A.exr B.exr`: errors of A against the reference B (core/image_compare.h).
#include <iomanip>
#include <iostream>

#include "client/commands.h"
#include "core/film.h"
#include "core/image_compare.h"

namespace smokevis::client {
namespace {
struct CompareOptions {
  std::string a, b;
  bool json = false;
};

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
  cmd->callback([o] {
    const Image a = readSpectralExr(o->a), b = readSpectralExr(o->b);
    const ImageComparison c = compareImages(a, b, o->a, o->b);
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
