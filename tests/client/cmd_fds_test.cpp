// The FDS subcommands end to end through the smokevis binary.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace fs = std::filesystem;

namespace {

const std::string kBin = SMOKEVIS_BIN_DIR "/smokevis";
const std::string kSmv = SMOKEVIS_DATA_DIR "/fds/corridor/corridor.smv";

int run(const std::string& args, std::string* out) {
  const fs::path log = fs::temp_directory_path() / ("smokevis_cmd_fds_" + std::to_string(::getpid()) + ".log");
  const int rc = std::system((kBin + " " + args + " > " + log.string() + " 2>&1").c_str());
  std::stringstream ss;
  ss << std::ifstream(log).rdbuf();
  *out = ss.str();
  fs::remove(log);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

fs::path temp(const std::string& n) {
  fs::path d = fs::temp_directory_path() / ("smokevis_cmd_fds_" + n + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

}  // namespace

TEST(CmdFds, InfoListsMeshesTimesQuantities) {
  std::string out;
  ASSERT_EQ(run("fds info " + kSmv, &out), 0) << out;
  EXPECT_NE(out.find("CORRIDOR"), std::string::npos) << out;
  EXPECT_NE(out.find("IJK 50 x 10 x 12"), std::string::npos) << out;
  EXPECT_NE(out.find("120.00 s"), std::string::npos) << out;
  EXPECT_NE(out.find("SOOT EXTINCTION COEFFICIENT"), std::string::npos) << out;
}

TEST(CmdFds, Fds2VdbWritesKeyframes) {
  const fs::path d = temp("vdb");
  std::string out;
  ASSERT_EQ(run("fds2vdb " + kSmv + " --out " + d.string() + " --source smoke3d --times 30,60 --transform translate:1,2,3", &out), 0)
      << out;
  std::ifstream jf(d / "keyframes.json");
  ASSERT_TRUE(jf) << out;
  const auto j = nlohmann::json::parse(jf);
  ASSERT_EQ(j["keyframes"].size(), 2u);
  EXPECT_NEAR(j["keyframes"][0]["time"].get<double>(), 30.0, 0.05);
  EXPECT_TRUE(fs::exists(d / j["keyframes"][1]["vdb"].get<std::string>()));
  EXPECT_EQ(j["transform"][3], 1.0);
  // The case is recorded relative to the output folder, and resolves from there.
  const fs::path fds_case = j["fds_case"].get<std::string>();
  EXPECT_TRUE(fds_case.is_relative()) << fds_case;
  EXPECT_TRUE(fs::equivalent(d / fds_case, kSmv)) << fds_case;
  fs::remove_all(d);
}

TEST(CmdFds, BadInputExitsWithCode2NamingTheFile) {
  const fs::path d = temp("bad");
  fs::create_directories(d);
  for (const auto& e : fs::directory_iterator(fs::path(kSmv).parent_path())) fs::copy(e.path(), d / e.path().filename());
  fs::resize_file(d / "corridor_1_60p01.q", 1000);
  std::string out;
  EXPECT_EQ(run("fds2vdb " + (d / "corridor.smv").string() + " --out " + (d / "out").string(), &out), 2);
  EXPECT_NE(out.find("corridor_1_60p01.q: record 3"), std::string::npos) << out;
  EXPECT_EQ(run("fds2vdb " + (d / "corridor.smv").string() + " --out " + (d / "out").string() + " --transform scale:2", &out), 2);
  EXPECT_NE(out.find("unknown placement step"), std::string::npos) << out;
  fs::remove_all(d);
}
