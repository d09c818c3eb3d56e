// A whole visibility study without smoke in an emitting enclosure: classic and rendered rows for
// every (time, point, sign), frames, rows files and the report in the output folder.
#include "study/visibility_study.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "core/geometry.h"
#include "core/media.h"
#include "study/study_runner.h"
#include "tests/common/test_scenes.h"

namespace smokevis {
namespace {

using namespace smokevis::testing;

// A 0.4 m x 0.2 m sign "EXIT-1" of 30 cd/m² at the origin facing +z, in front of an emitting wall of
// 10 cd/m² at z = -h (facing +z), the rest black: contrast 30 / 10 − 1 = 2 without a medium.
Scene signBeforeEmittingWall(float h) {
  Scene s;
  s.object_names = {"enclosure", "EXIT-1"};
  const uint32_t black = addMaterial(s, 0.0f, "black");
  addAreaLightQuad(s, {-h, -h, -h}, {h, -h, -h}, {h, h, -h}, {-h, h, -h}, 10.0, black);
  const int32_t id = addAreaLightQuad(s, {-0.2f, -0.1f, 0}, {0.2f, -0.1f, 0}, {0.2f, 0.1f, 0}, {-0.2f, 0.1f, 0}, 30.0, black);
  for (uint32_t t = s.lights[id].tri_begin; t < s.lights[id].tri_begin + 2; ++t) s.mesh.object[t] = 1;
  return s;
}

TEST(VisibilityStudy, RowsFramesAndReport) {
  const Scene s = signBeforeEmittingWall(5);
  RayTracer tracer(s);

  Sign sign;
  sign.id = "EXIT-1";
  sign.position = {0, 0, 0};
  sign.normal = {0, 0, 1};
  sign.object = "EXIT-1";
  Route route;
  route.id = "corridor";
  route.polyline = {{0, 0, 2}, {0, 0, 6}};
  route.spacing = 0;  // the two vertices
  const double k = 0.2;  // classic: V = 8 / 0.2 = 30 m (capped): visible from 2 and 6 m

  VisibilityStudyParams p;
  p.out_dir = (std::filesystem::temp_directory_path() / "smokevis_visibility_study_test").string();
  std::filesystem::remove_all(p.out_dir);
  p.study = {{"name", "furnace"}};
  p.view.width = p.view.height = 24;
  p.view.settings.spp = 1;
  const auto r = runVisibilityStudy(s, tracer, {sign}, {route}, {0.0, 30.0},
                                    [k](const Vec3&, double) { return float(k); }, p);
  ASSERT_EQ(r.rows.size(), 4u);  // 2 times x 2 points x 1 sign
  for (const auto& row : r.rows) {
    EXPECT_TRUE(row.has_classic);
    EXPECT_TRUE(row.classic_visible);
    ASSERT_TRUE(row.has_rendered);
    ASSERT_TRUE(row.rendered_valid) << row.reason;
    EXPECT_NEAR(row.contrast, 2.0, 0.01);  // 30 / 10 − 1, no medium
    EXPECT_TRUE(row.rendered_visible);
    EXPECT_FALSE(row.frame_false_colour.empty());
    EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(p.out_dir) / row.frame_false_colour));
  }
  for (const auto& f : {r.rows_csv, r.rows_json, r.report_html}) EXPECT_TRUE(std::filesystem::exists(f)) << f;
  std::ifstream in(r.report_html);
  std::stringstream html;
  html << in.rdbuf();
  EXPECT_NE(html.str().find("Sign EXIT-1 stays visible from every route point up to t = 30 s"), std::string::npos);
  EXPECT_NE(html.str().find("data:image/png;base64,"), std::string::npos);
  EXPECT_EQ(readRowsCsv(r.rows_csv).size(), 4u);
  EXPECT_EQ(rowFrameStem(r.rows[0]), "t00000.00_corridor_p0_EXIT-1");
  std::filesystem::remove_all(p.out_dir);
}

// The study runner runs the visibility study when the study names signs and routes: frames as
// before, plus rows.csv, rows.json, report.html and the summary in study_stats.json. K comes from
// the scene's media: a purely absorbing slab 0.5 <= z <= 1.5 of K = 0.8 /m between the sign (z = 0)
// and the observers (z = 2, 6), so K̄ = 0.8 · 1 m / d exactly, V = min(8 / K̄, 30) = 20 m at 2 m
// and 30 m at 6 m; sign and surround are seen through the same slab, so the rendered contrast stays
// 30 / 10 − 1 = 2 (transmittance cancels in the ratio) up to the obliquity of the surround rays:
// they cross the slab at up to ~12° off axis at d = 2 m (1 / cos 12° = 1.022 m of slab), which raises
// the contrast by at most 3 (e^{0.8 · 0.022} − 1) ≈ 0.05; hence the 0.05 tolerance.
TEST(VisibilityStudy, StudyRunnerRunsItWhenTheStudyNamesSignsAndRoutes) {
  namespace fs = std::filesystem;
  const float h = 5;
  Scene s = signBeforeEmittingWall(h);
  const float K = 0.8f;
  auto slab = Medium::homogeneousBox("slab", Bounds3{{-h, -h, 0.5f}, {h, h, 1.5f}}, K);
  slab->setAlbedo(Spectrum(0.0f));
  s.media.push_back(slab);
  s.camera.position = {0, 0, 4};
  s.camera.look_at = {0, 0, 0};
  s.camera.up = {0, 1, 0};
  RayTracer tracer(s);

  const fs::path out = fs::temp_directory_path() / "smokevis_study_runner_visibility_test";
  fs::remove_all(out);
  const nlohmann::json j = nlohmann::json::parse(R"({
    "format": "smokevis-study/1", "name": "slab", "scene": "/nonexistent/scene.json",
    "times": [0, 30], "resolution": [8, 8], "spp": 1,
    "outputs": {"exr": false, "luminance": false, "png": true},
    "visibility": {"resolution": [24, 24], "spp": 1, "exr": false,
      "signs_routes": {"format": "smokevis-signs-routes/1", "up": [0, 1, 0],
        "signs": [{"id": "EXIT-1", "type": "emitting", "position": [0, 0, 0], "normal": [0, 0, 1], "object": "EXIT-1"}],
        "routes": [{"id": "corridor", "points": [[0, 0, 2], [0, 0, 6]], "spacing": 0}]}}})");
  const Study study = parseStudy(j, "study.json", "");
  ASSERT_TRUE(study.visibility.enabled);
  // The visibility block survives the trip to the daemon (studyToJson inlines the signs and routes).
  EXPECT_TRUE(parseStudy(studyToJson(study), "daemon", "").visibility.enabled);
  StudyRunOptions opt;
  opt.out_dir = out.string();
  const StudyRunResult r = runStudy(study, s, tracer, nullptr, opt);
  ASSERT_FALSE(r.cancelled);
  EXPECT_EQ(r.frames.size(), 2u);
  for (const char* f : {"rows.csv", "rows.json", "report.html", "study_stats.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const auto rows = readRowsCsv((out / "rows.csv").string());
  ASSERT_EQ(rows.size(), 4u);  // 2 times x 2 points x 1 sign
  for (const auto& row : rows) {
    const double d = row.distance_m;
    SCOPED_TRACE("t = " + std::to_string(row.time_s) + ", d = " + std::to_string(d));
    EXPECT_NEAR(row.k_mean, K * 1.0 / d, 1e-3 * K);
    EXPECT_NEAR(row.visibility_m, std::min(8.0 / (K / d), 30.0), 0.05);
    EXPECT_TRUE(row.classic_visible);
    ASSERT_TRUE(row.rendered_valid) << row.reason;
    EXPECT_NEAR(row.contrast, 2.0, 0.05);
    EXPECT_TRUE(row.rendered_visible);
  }
  const auto stats = nlohmann::json::parse(std::ifstream(out / "study_stats.json"));
  ASSERT_TRUE(stats.contains("visibility"));
  EXPECT_EQ(stats["visibility"]["rows"], 4);
  EXPECT_TRUE(stats["visibility"]["route_aset_s"]["corridor"]["classic"].is_null());  // never lost
  EXPECT_TRUE(stats["visibility"]["route_aset_s"]["corridor"]["rendered"].is_null());
  EXPECT_TRUE(stats["visibility"]["route_aset_seen_until_s"]["corridor"]["rendered"].is_null());
  fs::remove_all(out);
}

}  // namespace
}  // namespace smokevis
