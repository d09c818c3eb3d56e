// `smokevis visibility-classic` end to end through the smokevis binary: obstructions from --scene,
// the warning without it, paths in classic_rows.json relative to the output folder.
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
const std::string kScene = SMOKEVIS_SOURCE_DIR "/scenes/fds-corridor/scene.json";

std::string slurp(const fs::path& p) {
  std::stringstream ss;
  ss << std::ifstream(p).rdbuf();
  return ss.str();
}

// Runs smokevis with `args`; stdout and stderr separately.
int run(const std::string& args, std::string* out, std::string* err) {
  const std::string stem = "smokevis_cmd_visibility_" + std::to_string(::getpid());
  const fs::path o = fs::temp_directory_path() / (stem + ".out"), e = fs::temp_directory_path() / (stem + ".err");
  const int rc = std::system((kBin + " " + args + " > " + o.string() + " 2> " + e.string()).c_str());
  *out = slurp(o);
  *err = slurp(e);
  fs::remove(o);
  fs::remove(e);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

fs::path temp(const std::string& n) {
  fs::path d = fs::temp_directory_path() / ("smokevis_cmd_visibility_" + n + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// The bundled corridor (10 m x 2 m, walls at y = 0 and y = 2) seen from one centreline point
// (6, 1, 1.8): its real exit sign over the door, and a sign "hidden" at y = 2.5 behind the y = 2
// wall, facing the corridor, 1.53 m from the observer — every sight line to it crosses the wall.
fs::path writeSigns(const fs::path& dir) {
  const fs::path p = dir / "signs.json";
  std::ofstream(p) << R"({"format": "smokevis-signs-routes/1",
    "signs": [
      {"id": "exit-door", "type": "emitting", "position": [9.98, 1.0, 2.2], "normal": [-1, 0, 0]},
      {"id": "hidden", "type": "emitting", "position": [6.0, 2.5, 1.5], "normal": [0, -1, 0]}],
    "routes": [{"id": "mid", "points": [[6.0, 1.0, 0.0]], "eye_height": 1.8, "spacing": 0}]})";
  return p;
}

nlohmann::json rowsJson(const fs::path& out) {
  std::ifstream f(out / "classic_rows.json");
  EXPECT_TRUE(f) << out;
  return f ? nlohmann::json::parse(f) : nlohmann::json();
}

// A path recorded in classic_rows.json: relative to the output folder, resolving to `target`.
void expectRelativeTo(const fs::path& out, const nlohmann::json& recorded, const std::string& target) {
  ASSERT_TRUE(recorded.is_string()) << recorded;
  const fs::path p = recorded.get<std::string>();
  EXPECT_TRUE(p.is_relative()) << p;
  EXPECT_TRUE(fs::equivalent(out / p, target)) << p;
}

}  // namespace

TEST(CmdVisibility, SceneWallHidesSignAndSaysWhy) {
  const fs::path d = temp("scene");
  const fs::path signs = writeSigns(d);
  const fs::path out = d / "out";
  std::string so, se;
  ASSERT_EQ(run("visibility-classic " + kSmv + " --signs " + signs.string() + " --out " + out.string() + " --scene " +
                    kScene,
                &so, &se),
            0)
      << so << se;
  EXPECT_EQ(se.find("not checked"), std::string::npos) << se;
  EXPECT_NE(so.find("obstructions checked against"), std::string::npos) << so;
  const auto j = rowsJson(out);
  EXPECT_EQ(j["obstructions_checked"], true);
  size_t hidden = 0, exit_rows = 0;
  for (const auto& r : j["rows"]) {
    EXPECT_EQ(r["line_of_sight_checked"], true);
    if (r["sign"] == "hidden") {
      ++hidden;
      EXPECT_EQ(r["line_of_sight"], false) << r;
      EXPECT_EQ(r["obstructed"], true) << r;
      EXPECT_EQ(r["classic_visible"], false) << r;
      EXPECT_NE(r["reason"].get<std::string>().find("line of sight blocked by scene geometry"), std::string::npos) << r;
    } else {
      ++exit_rows;  // in plain view; the soffit it hangs on does not hide it
      EXPECT_EQ(r["line_of_sight"], true) << r;
      EXPECT_EQ(r["reason"].get<std::string>().find("blocked"), std::string::npos) << r;
    }
  }
  EXPECT_EQ(hidden, 6u);  // the six PLOT3D dumps
  EXPECT_EQ(exit_rows, 6u);
  // The CSV says the same.
  const std::string csv = slurp(out / "classic_rows.csv");
  EXPECT_NE(csv.find(",hidden,emitting,"), std::string::npos);
  EXPECT_NE(csv.find(",0,1,0,1,line of sight blocked by scene geometry"), std::string::npos) << csv;
  // Paths are relative to the output folder and resolve back to the inputs.
  expectRelativeTo(out, j["fds_case"], kSmv);
  expectRelativeTo(out, j["scene"], kScene);
  fs::remove_all(d);
}

TEST(CmdVisibility, WithoutSceneWarnsObstructionsAreNotChecked) {
  const fs::path d = temp("noscene");
  const fs::path signs = writeSigns(d);
  const fs::path out = d / "out";
  std::string so, se;
  ASSERT_EQ(run("visibility-classic " + kSmv + " --signs " + signs.string() + " --out " + out.string(), &so, &se), 0)
      << so << se;
  EXPECT_NE(se.find("warning"), std::string::npos) << se;
  EXPECT_NE(se.find("obstructions are NOT checked"), std::string::npos) << se;
  EXPECT_NE(se.find("--scene"), std::string::npos) << se;
  const auto j = rowsJson(out);
  EXPECT_EQ(j["obstructions_checked"], false);
  EXPECT_TRUE(j["scene"].is_null());
  bool hidden_seen = false;
  for (const auto& r : j["rows"]) {
    EXPECT_EQ(r["line_of_sight_checked"], false) << r;
    EXPECT_EQ(r["line_of_sight"], true) << r;  // assumed, not checked
    hidden_seen = hidden_seen || (r["sign"] == "hidden" && r["classic_visible"] == true);
  }
  // What the warning is about: the sign behind the wall counts as visible in thin smoke.
  EXPECT_TRUE(hidden_seen);
  expectRelativeTo(out, j["fds_case"], kSmv);
  fs::remove_all(d);
}

TEST(CmdVisibility, MissingSceneIsAnInputError) {
  const fs::path d = temp("missing");
  const fs::path signs = writeSigns(d);
  std::string so, se;
  EXPECT_EQ(run("visibility-classic " + kSmv + " --signs " + signs.string() + " --out " + (d / "out").string() +
                    " --scene " + (d / "nope.json").string(),
                &so, &se),
            2)
      << so << se;
  EXPECT_NE(se.find("nope.json"), std::string::npos) << se;
  fs::remove_all(d);
}
