#pragma once
// Reading a user's input file whole (scene, study, signs-and-routes, rows files): it must be a
// regular file (not /dev/zero, a FIFO or a directory, which would never end or never start) of
// at most max_bytes. Throws InputError naming the file and `what` it was meant to be.
#include <cstdint>
#include <string>

namespace smokevis {

inline constexpr uint64_t kMaxInputFileBytes = uint64_t(256) << 20;  // 256 MiB

std::string readInputFile(const std::string& path, const std::string& what, uint64_t max_bytes = kMaxInputFileBytes);

}  // namespace smokevis
