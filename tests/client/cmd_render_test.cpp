// `smokevis render | illuminance | compare`: runs the real binary.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/client/run_cli.h"

namespace {

using smokevis::testing::CliResult;
using smokevis::testing::runCli;

std::string tmp(const std::string& name) { return testing::TempDir() + "/smokevis_cmd_render_" + name; }

// Point light of I cd at height h over a black floor (scene in mm to exercise the unit handling),
// with `media` (a JSON array's items) around it.
std::string floorScene(const std::string& name, const std::string& media, int width, int height) {
  const std::string f = tmp(name);
  std::ofstream(f) << R"({
    "format": "smokevis-scene/1", "units": "mm",
    "materials": {"black": {"reflectance": {"constant": 0.0}}},
    "objects": [{"type": "quad", "material": "black",
                 "vertices": [[-5000, 0, -5000], [-5000, 0, 5000], [5000, 0, 5000], [5000, 0, -5000]]}],
    "lights": [{"type": "point", "position": [0, 2000, 0], "intensity": 300, "spectrum": {"illuminant": "A"}}],
    "media": [)" << media << R"(],
    "camera": {"position": [0, 1000, 4000], "look_at": [0, 0, 0], "vfov": 50, "width": )"
                   << width << R"(, "height": )" << height << "}\n  }";
  return f;
}

std::string pointScene() { return floorScene("point.json", "", 16, 12); }

// The same floor and light inside a 4 m x 1.5 m x 4 m homogeneous haze.
std::string hazeScene() {
  return floorScene("haze.json",
                    R"({"name": "haze", "bounds": {"min": [-2000, 0, -2000], "max": [2000, 1500, 2000]},
                        "extinction": 0.45, "albedo": 0.5})",
                    8, 6);
}

}  // namespace

// The command line may not ask for more pixels than a scene file may (2^26): refused before rendering.
TEST(CmdRender, RefusesMorePixelsThanASceneMayHave) {
  const CliResult r = runCli("render " + pointScene() + " --width 16384 --height 16384 --out " + tmp("huge.exr"));
  EXPECT_EQ(r.rc, 2) << r.out;
  EXPECT_NE(r.out.find("at most 67108864 pixels"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(tmp("huge.exr")));
}

TEST(CmdRender, WritesExrPngAndStats) {
  const std::string scene = pointScene();
  const CliResult r = runCli("render " + scene + " --spp 4 --width 20 --height 10 --seed 3 --threads 1 --out " +
                             tmp("a.exr") + " --png " + tmp("a.png") + " --stats " + tmp("a.json"));
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_TRUE(std::filesystem::exists(tmp("a.exr")));
  EXPECT_TRUE(std::filesystem::exists(tmp("a.png")));
  std::ifstream sf(tmp("a.json"));
  const auto j = nlohmann::json::parse(sf);
  for (const char* k : {"wall_seconds", "rays", "spectral_bands", "width", "height", "spp", "method", "nonfinite_rejected"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["spectral_bands"], 41);
  EXPECT_EQ(j["width"], 20);
  EXPECT_EQ(j["height"], 10);
  EXPECT_EQ(j["spp"], 4);
  EXPECT_EQ(j["method"], "pt");
  EXPECT_EQ(j["nonfinite_rejected"], 0);
  EXPECT_GT(j["rays"].get<double>(), 0);
  // Same seed, two threads: identical file; compare reports zero error.
  const CliResult r2 = runCli("render " + scene + " --spp 4 --width 20 --height 10 --seed 3 --threads 2 --out " + tmp("b.exr"));
  ASSERT_EQ(r2.rc, 0) << r2.out;
  const CliResult c = runCli("compare --json " + tmp("a.exr") + " " + tmp("b.exr"));
  ASSERT_EQ(c.rc, 0) << c.out;
  const auto cj = nlohmann::json::parse(c.out);
  EXPECT_EQ(cj["luminance"]["rel_rmse"].get<double>(), 0.0);
  EXPECT_EQ(cj["bands"].size(), 41u);
  const CliResult t = runCli("compare " + tmp("a.exr") + " " + tmp("b.exr"));
  EXPECT_EQ(t.rc, 0);
  EXPECT_NE(t.out.find("luminance"), std::string::npos);
}

TEST(CmdIlluminance, PointSourceInverseSquareThroughTheCli) {
  const std::string scene = pointScene();
  const std::string sensors = tmp("sensors.csv");
  // (the fifth faces down, away from the light and the floor: no sample can carry light to it)
  std::ofstream(sensors)
      << "x,y,z,nx,ny,nz\n# floor points, mm\n0,0,0,0,1,0\n1500,0,0,0,1,0\n-1000,0,2000,0,1,0\n0,1000,0,0,2,0\n"
         "500,0,500,0,-1,0\n";
  const CliResult r = runCli("illuminance " + scene + " --sensors " + sensors + " --out " + tmp("lux.csv") + " --samples 8");
  ASSERT_EQ(r.rc, 0) << r.out;
  std::ifstream f(tmp("lux.csv"));
  std::string line;
  std::getline(f, line);
  EXPECT_EQ(line, "x,y,z,nx,ny,nz,lux,lux_stderr,samples_nonzero");
  const double pts[4][3] = {{0, 0, 0}, {1.5, 0, 0}, {-1, 0, 2}, {0, 1, 0}};
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(std::getline(f, line));
    std::stringstream ss(line);
    std::vector<double> v;
    std::string cell;
    while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 9u);
    const double dx = -pts[i][0], dy = 2 - pts[i][1], dz = -pts[i][2];
    const double d2 = dx * dx + dy * dy + dz * dz;
    const double ref = 300 * (dy / std::sqrt(d2)) / d2;
    EXPECT_NEAR(v[6], ref, 0.01 * ref) << line;
    EXPECT_LE(v[7], 0.003 * ref);
    EXPECT_EQ(v[8], 8) << "every sample carries the point light's NEE";
  }
  // The unlit sensor: 0 ± 0 lux with no sample carrying light, and the client says so, naming it.
  ASSERT_TRUE(std::getline(f, line));
  EXPECT_EQ(line, "500,0,500,0,-1,0,0,0,0");
  EXPECT_NE(r.out.find("warning: 1 of 5 sensors (number 5 in " + sensors + ") got no light in any of their 8 samples"),
            std::string::npos)
      << r.out;
}

// `--volume-zone`: reaches the volume cache (STATS names the kind; spherical zones place records
// of their own), and anything but the three kinds is refused naming the option and the kinds.
TEST(CmdRender, VolumeZoneOptionReachesTheVolumeCache) {
  const std::string scene = hazeScene();
  const std::string common = "render " + scene + " --method aric --spp 1 --record-samples 16 --chi 0.3 --threads 2";
  std::map<std::string, double> records;
  for (const char* zone : {"", "adaptive", "sphere-min", "sphere-harmonic"}) {
    const std::string z = zone;
    const std::string stats = tmp("zone_" + z + ".json");
    const CliResult r =
        runCli(common + (z.empty() ? "" : " --volume-zone " + z) + " --out " + tmp("zone.exr") + " --stats " + stats);
    ASSERT_EQ(r.rc, 0) << z << "\n" << r.out;
    std::ifstream f(stats);
    const auto j = nlohmann::json::parse(f);
    EXPECT_EQ(j["volume_zone"], z.empty() ? "adaptive" : z) << "the default is adaptive";
    EXPECT_GT(j["volume_records"].get<double>(), 0) << z;
    EXPECT_EQ(j["nonfinite_rejected"], 0) << z;
    records[z] = j["volume_records"].get<double>();
  }
  EXPECT_EQ(records[""], records["adaptive"]);
  EXPECT_NE(records["sphere-min"], records["adaptive"]);
  const CliResult bad = runCli(common + " --volume-zone sphere --out " + tmp("zone.exr"));
  EXPECT_EQ(bad.rc, 2) << bad.out;
  for (const char* s : {"--volume-zone", "sphere", "adaptive", "sphere-min", "sphere-harmonic"})
    EXPECT_NE(bad.out.find(s), std::string::npos) << s << "\n" << bad.out;
}

// Without --spp the render takes the method's default: 64 for pt, whose samples are light paths; 16
// for a cache, whose samples are camera rays and record lookups; 4 for aric in smoke. STATS says
// which count was used, and an explicit --spp wins.
TEST(CmdRender, DefaultSamplesPerPixelFollowTheMethod) {
  struct Case {
    std::string scene, args;
    int spp;
  };
  const std::string point = pointScene(), haze = hazeScene();
  const std::vector<Case> cases = {{point, "--method pt", 64},
                                   {point, "--method aric --record-samples 16", 16},
                                   {point, "--method hmdic --record-samples 16", 16},
                                   {haze, "--method aric --record-samples 16 --chi 0.3", 4},
                                   {haze, "--method aric --record-samples 16 --chi 0.3 --spp 3", 3}};
  for (const Case& c : cases) {
    const std::string stats = tmp("default_spp.json");
    std::filesystem::remove(stats);
    const CliResult r = runCli("render " + c.scene + " " + c.args + " --width 8 --height 6 --threads 2 --out " +
                               tmp("default_spp.exr") + " --stats " + stats);
    ASSERT_EQ(r.rc, 0) << c.args << "\n" << r.out;
    std::ifstream f(stats);
    const auto j = nlohmann::json::parse(f);
    EXPECT_EQ(j["spp"], c.spp) << c.scene << " " << c.args;
    EXPECT_NE(r.out.find(std::to_string(c.spp) + " spp"), std::string::npos) << r.out;
  }
}

TEST(CmdRender, BadInputExitsWithCode2AndAClearMessage) {
  const std::string scene = pointScene();
  const std::string bad_csv = tmp("bad.csv"), nan_csv = tmp("nan.csv"), zero_csv = tmp("zero.csv"), not_exr = tmp("not.exr");
  std::ofstream(bad_csv) << "1,2,3\n";
  std::ofstream(nan_csv) << "0,0,0,0,1,0\n0,nan,0,0,1,0\n";
  std::ofstream(zero_csv) << "0,0,0,0,0,0\n";
  std::ofstream(not_exr) << "hello";
  const std::string ok = " --out " + tmp("x.exr");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"render " + tmp("missing.json") + ok, "does not exist"},
      {"render " + scene, "--out is required"},
      {"render " + scene + " --spp 0" + ok, "--spp"},
      {"render " + scene + " --width -3" + ok, "--width"},
      {"render " + scene + " --method nonsense" + ok, "unknown method 'nonsense'"},
      {"render " + scene + " --out /no/such/dir/x.exr", "does not exist; create it first"},
      {"render " + scene + " --out " + tmp("x.png"), "expected a .exr file name"},
      {"render " + scene + ok + " --rmin 2 --rmax 1", "--rmin"},
      {"render " + scene + ok + " --threads -1", "--threads"},
      {"render " + scene + ok + " --frobnicate", "frobnicate"},
      {"illuminance " + scene + " --sensors " + bad_csv + " --out " + tmp("l.csv"), "line 1: expected 6 numbers"},
      {"illuminance " + scene + " --sensors " + nan_csv + " --out " + tmp("l.csv"), "line 2"},
      {"illuminance " + scene + " --sensors " + zero_csv + " --out " + tmp("l.csv"), "normal (nx,ny,nz) is zero"},
      {"illuminance " + scene + " --sensors " + bad_csv + " --out " + tmp("l.csv") + " --samples 0", "--samples"},
      {"compare " + not_exr + " " + not_exr, "cannot read as OpenEXR"},
  };
  for (const auto& [args, expect] : cases) {
    const CliResult r = runCli(args);
    EXPECT_EQ(r.rc, 2) << args << "\n" << r.out;
    EXPECT_NE(r.out.find(expect), std::string::npos) << args << "\n" << r.out;
  }
  // Images of different sizes.
  ASSERT_EQ(runCli("render " + scene + " --spp 1 --width 8 --height 8 --out " + tmp("s8.exr")).rc, 0);
  ASSERT_EQ(runCli("render " + scene + " --spp 1 --width 9 --height 8 --out " + tmp("s9.exr")).rc, 0);
  const CliResult m = runCli("compare " + tmp("s8.exr") + " " + tmp("s9.exr"));
  EXPECT_EQ(m.rc, 2);
  EXPECT_NE(m.out.find("same size"), std::string::npos) << m.out;
}

TEST(CmdRender, HelpOnEverySubcommand) {
  for (const char* c : {"render", "illuminance", "compare"}) {
    const CliResult r = runCli(std::string(c) + " --help");
    EXPECT_EQ(r.rc, 0) << c;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << c;
  }
}
