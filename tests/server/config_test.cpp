// smokevisd's configuration: the listen address's port range, the log levels and the limits a
// config file may set (max_pixels at most 2^26: pixel ids are 32-bit).
#include "server/config.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"

using namespace smokevis::server;
namespace fs = std::filesystem;

namespace {
std::string configError(const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("smokevis_config_" + std::to_string(::getpid()) + ".json");
  std::ofstream(p) << text;
  ServerConfig c;
  std::string err;
  try {
    loadConfigFile(p.string(), c);
  } catch (const smokevis::InputError& e) {
    err = e.what();
  }
  fs::remove(p);
  return err;
}
}  // namespace

TEST(Config, ListenAddressNeedsAPortInRange) {
  for (const char* ok : {"127.0.0.1:0", "127.0.0.1:50051", "127.0.0.1:65535", "[::1]:50051", "localhost:1",
                         "unix:smokevisd.sock"})
    EXPECT_EQ(listenAddressError(ok), "") << ok;
  for (const char* bad : {"127.0.0.1:99999", "127.0.0.1:65536", "127.0.0.1:-1", "127.0.0.1:", "127.0.0.1",
                          "127.0.0.1:80a", ":50051", "[::1]"}) {
    const std::string e = listenAddressError(bad);
    EXPECT_NE(e.find(std::string("'") + bad + "'"), std::string::npos) << bad << ": " << e;
    EXPECT_NE(e.find("PORT in 0..65535"), std::string::npos) << bad << ": " << e;
  }
}

TEST(Config, FileRefusesAnUnknownLogLevelABadListenAndTooManyPixels) {
  EXPECT_EQ(configError(R"({"log_level": "debug", "limits": {"max_pixels": 67108864}})"), "");
  EXPECT_NE(configError(R"({"log_level": "bogus"})").find("/log_level: expected one of trace, debug, info"),
            std::string::npos);
  EXPECT_NE(configError(R"({"listen": "127.0.0.1:99999"})").find("/listen: listen address '127.0.0.1:99999'"),
            std::string::npos);
  const std::string e = configError(R"({"limits": {"max_pixels": 4294967296}})");
  EXPECT_NE(e.find("/limits/max_pixels: expected a number in [1.000000, 67108864.000000]"), std::string::npos) << e;
}
