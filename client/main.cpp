// smokevis: the command-line client. Runs work in-process through study/ when no --server is
// named; the subcommands live in client/cmd_*.cpp and register themselves (client/commands.h).
#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <iostream>

#include "client/commands.h"
#include "core/error.h"
#include "core/input_check.h"

namespace smokevis::client {

std::vector<std::pair<int, Registrar>>& commandRegistry() {
  static std::vector<std::pair<int, Registrar>> r;
  return r;
}

CommandRegistration::CommandRegistration(int order, Registrar r) {
  commandRegistry().emplace_back(order, std::move(r));
}

}  // namespace smokevis::client

int main(int argc, char** argv) {
  using namespace smokevis::client;
  // The child that reads a scene first for the in-process commands (core/input_check.h).
  if (argc >= 2 && std::strcmp(argv[1], "--check-input") == 0) return smokevis::runInputCheck(argc, argv);
  // SMOKEVIS_NO_INPUT_CHECK=1 skips it (a trusted scene too large for the child's limits).
  if (const char* off = std::getenv("SMOKEVIS_NO_INPUT_CHECK"); !off || std::strcmp(off, "1") != 0)
    smokevis::setInputCheckExecutable("/proc/self/exe", "smokevis");
  CLI::App app{"smokevis — spectral lighting and visibility in smoke-filled buildings"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Show help for all subcommands");
  auto& reg = commandRegistry();
  std::stable_sort(reg.begin(), reg.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (auto& [order, f] : reg) f(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  } catch (const smokevis::InputError& e) {
    std::cerr << "smokevis: " << e.what() << "\n";
    return 2;
  } catch (const UsageError& e) {
    std::cerr << "smokevis: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "smokevis: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
