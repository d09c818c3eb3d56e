// A whole visibility study without smoke in an emitting enclosure: classic and rendered rows for
// every (time, point, sign), frames, rows files and the report in the output folder.
#include "study/visibility_study.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "core/geometry.h"
#include "tests/common/test_scenes.h"

namespace smokevis {
namespace {

using namespace smokevis::testing;

TEST(VisibilityStudy, RowsFramesAndReport) {
  Scene s;
  s.object_names = {"enclosure", "EXIT-1"};
  const uint32_t black = addMaterial(s, 0.0f, "black");
  const float h = 5;
  // Emitting walls only where the camera looks (z = -h, facing +z), the rest black.
  addAreaLightQuad(s, {-h, -h, -h}, {h, -h, -h}, {h, h, -h}, {-h, h, -h}, 10.0, black);
  const int32_t id = addAreaLightQuad(s, {-0.2f, -0.1f, 0}, {0.2f, -0.1f, 0}, {0.2f, 0.1f, 0}, {-0.2f, 0.1f, 0}, 30.0, black);
  for (uint32_t t = s.lights[id].tri_begin; t < s.lights[id].tri_begin + 2; ++t) s.mesh.object[t] = 1;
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

}  // namespace
}  // namespace smokevis
