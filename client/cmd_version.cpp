// `smokevis version`: build information.
#include <iostream>

#include "client/commands.h"
#include "core/spectrum.h"

namespace smokevis::client {
namespace {
const CommandRegistration reg(1000, [](CLI::App& app) {
  auto* cmd = app.add_subcommand("version", "Print version and build information");
  cmd->callback([] {
    std::cout << "smokevis 0.1.0, " << kSpectrumBands << " spectral bands " << kLambdaMin << "-" << kLambdaMax
              << " nm\n";
  });
});
}  // namespace
}  // namespace smokevis::client
