// Runs the real `smokevis` binary of this build with a command line, stdout and stderr together.
#pragma once

#include <array>
#include <cstdio>
#include <string>
#include <sys/wait.h>

namespace smokevis::testing {

struct CliResult {
  int rc;           // exit code (-1: killed by a signal)
  std::string out;  // stdout and stderr
};

inline CliResult runCli(const std::string& args) {
  const std::string cmd = std::string(SMOKEVIS_BIN_DIR) + "/smokevis " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace smokevis::testing
