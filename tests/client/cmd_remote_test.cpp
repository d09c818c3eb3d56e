// `smokevis keyframe add` refuses a mistaken command line before any RPC: no daemon is needed (the
// address is one nothing listens on). The daemon side is in tests/integration/keyframe_test.cpp.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/client/run_cli.h"

namespace {

using smokevis::testing::runCli;

const std::string kNoDaemon = "--server 127.0.0.1:1 ";

TEST(CmdRemote, KeyframeAddNamesAMissingFile) {
  const std::string missing = testing::TempDir() + "/smokevis_cmd_remote_missing.vdb";
  std::filesystem::remove(missing);
  const auto r = runCli(kNoDaemon + "keyframe add s " + missing + " --time 5");
  EXPECT_EQ(r.rc, 2) << r.out;  // an input error, not an internal one
  EXPECT_NE(r.out.find(missing), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("not found"), std::string::npos) << r.out;
}

TEST(CmdRemote, KeyframeAddTimeIsRequiredAndNegativeTimesAreTimes) {
  const std::string vdb = testing::TempDir() + "/smokevis_cmd_remote_some.vdb";
  std::ofstream(vdb) << "x";
  auto r = runCli(kNoDaemon + "keyframe add s " + vdb);
  EXPECT_EQ(r.rc, 2) << r.out;
  EXPECT_NE(r.out.find("--time T is required"), std::string::npos) << r.out;
  // --time=-1 is a time the user gave (the daemon judges it): the client goes on to connect, and
  // fails there instead of claiming that no time was given.
  r = runCli(kNoDaemon + "keyframe add s " + vdb + " --time=-1");
  EXPECT_NE(r.rc, 0);
  EXPECT_EQ(r.out.find("--time T is required"), std::string::npos) << r.out;
}

}  // namespace
