#include "core/input_file.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace smokevis {

std::string readInputFile(const std::string& path, const std::string& what, uint64_t max_bytes) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);  // follows symbolic links
  if (ec || !fs::exists(st)) throw InputError(path, "", "cannot open " + what + ": no such file");
  if (!fs::is_regular_file(st))
    throw InputError(path, "", "cannot read " + what + ": not a regular file (a directory, device or pipe)");
  const uint64_t size = fs::file_size(path, ec);
  if (ec) throw InputError(path, "", "cannot read " + what + ": " + ec.message());
  if (size > max_bytes)
    throw InputError(path, "", what + " is " + std::to_string(size) + " bytes; at most " + std::to_string(max_bytes) +
                                   " are read");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open " + what);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace smokevis
