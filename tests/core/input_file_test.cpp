// Reading a user's input file whole (core/input_file.cpp): regular files only, bounded in size,
// every refusal an InputError naming the file.
#include "core/input_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"

using namespace smokevis;
namespace fs = std::filesystem;

namespace {
std::string errorOf(const std::string& path, uint64_t max = kMaxInputFileBytes) {
  try {
    readInputFile(path, "the scene file", max);
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    return e.what();
  }
  return "";
}
}  // namespace

TEST(InputFile, ReadsARegularFileWhole) {
  const fs::path p = fs::temp_directory_path() / ("smokevis_input_file_" + std::to_string(::getpid()));
  std::ofstream(p, std::ios::binary) << std::string("{\"a\":\0 1}", 9);
  EXPECT_EQ(readInputFile(p.string(), "x"), std::string("{\"a\":\0 1}", 9));
  EXPECT_NE(errorOf(p.string(), 8).find("is 9 bytes; at most 8 are read"), std::string::npos);
  fs::remove(p);
  EXPECT_NE(errorOf(p.string()).find("no such file"), std::string::npos);
}

TEST(InputFile, DevicesPipesAndDirectoriesAreRefusedWithoutReading) {
  // /dev/zero never ends: reading it whole hangs, then runs out of memory.
  EXPECT_NE(errorOf("/dev/zero").find("not a regular file"), std::string::npos);
  EXPECT_NE(errorOf(fs::temp_directory_path().string()).find("not a regular file"), std::string::npos);
}
