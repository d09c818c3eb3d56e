// Rows: CSV/JSON round trips, Jin-equivalent distance, ASET and first-loss aggregation.
#include "study/visibility_rows.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/error.h"
#include "study/visibility_classic.h"

namespace smokevis {
namespace {

VisibilityRow row(double t, int point, const std::string& sign, bool classic_vis, bool rendered_vis) {
  VisibilityRow r;
  r.time_s = t;
  r.route = "corridor";
  r.point = point;
  r.position = {float(point), 1.8f, 1.0f};
  r.sign = sign;
  r.sign_type = "emitting";
  r.distance_m = 10 - point;
  r.has_classic = true;
  r.k_mean = 0.3;
  r.c_factor = 8;
  r.visibility_m = 8 / 0.3;
  r.classic_visible = classic_vis;
  r.has_rendered = true;
  r.rendered_valid = true;
  r.l_sign = 120.5;
  r.l_bg = 10.25;
  r.contrast = (r.l_sign - r.l_bg) / r.l_bg;
  r.rendered_visible = rendered_vis;
  r.reason = "";
  r.frame_false_colour = "frames/a,\"b\".png";
  return r;
}

TEST(VisibilityRows, JinEquivalentDistance) {
  // C = δ·e² at distance 3 with K̄ = 0.5: reaches δ at 3 + 2/0.5 = 7 m.
  EXPECT_NEAR(renderedVisibilityDistance(0.05 * std::exp(2.0), 0.05, 3.0, 0.5), 7.0, 1e-12);
  EXPECT_NEAR(renderedVisibilityDistance(-0.05 * std::exp(2.0), 0.05, 3.0, 0.5), 7.0, 1e-12);  // |C|
  EXPECT_NEAR(renderedVisibilityDistance(0.05 * std::exp(-1.0), 0.05, 3.0, 0.5), 1.0, 1e-12);  // below: < d
  EXPECT_EQ(renderedVisibilityDistance(100, 0.05, 3.0, 0.01), 30.0);                          // V_max
  EXPECT_EQ(renderedVisibilityDistance(0.1, 0.05, 3.0, 0.0), 30.0);                           // clear air
  EXPECT_EQ(renderedVisibilityDistance(0.01, 0.05, 3.0, 0.0), 0.0);
  EXPECT_EQ(renderedVisibilityDistance(0.0, 0.05, 3.0, 0.2), 0.0);
}

TEST(VisibilityRows, FromClassicRow) {
  ClassicRow c;
  c.time_s = 12;
  c.route = "r";
  c.point = 4;
  c.position = {1, 2, 3};
  c.sign = "EXIT-1";
  c.sign_type = "reflecting";
  c.distance_m = 6;
  c.k_mean = 0.6;
  c.c_factor = 3;
  c.visibility_m = 5;
  c.obstructed = false;
  c.classic_visible = false;
  const VisibilityRow r = visibilityRowFromClassic(c);
  EXPECT_TRUE(r.has_classic);
  EXPECT_FALSE(r.has_rendered);
  EXPECT_EQ(r.point, 4);
  EXPECT_EQ(r.sign_type, "reflecting");
  EXPECT_DOUBLE_EQ(r.visibility_m, 5);
  EXPECT_FALSE(r.visible(false));
  EXPECT_EQ(visibilityRowsFromClassic({c, c}).size(), 2u);
}

TEST(VisibilityRows, CsvRoundTrip) {
  std::vector<VisibilityRow> rows = {row(0, 0, "EXIT-1", true, true), row(10.5, 3, "EXIT,2", false, true)};
  rows[1].reason = "sign not resolved (2 pixels)";
  rows[1].veil_sign = 3.25;
  rows[1].has_veiling = true;
  const std::string csv = rowsToCsv(rows);
  EXPECT_EQ(csv.substr(0, 14), "time_s,route,p");
  const auto back = rowsFromCsv(csv, "rows.csv");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].sign, "EXIT,2");
  EXPECT_EQ(back[0].frame_false_colour, "frames/a,\"b\".png");
  EXPECT_DOUBLE_EQ(back[1].time_s, 10.5);
  EXPECT_EQ(back[1].point, 3);
  EXPECT_FLOAT_EQ(back[1].position.x, 3.0f);
  EXPECT_FALSE(back[1].classic_visible);
  EXPECT_TRUE(back[1].rendered_visible);
  EXPECT_TRUE(back[1].has_veiling);
  EXPECT_DOUBLE_EQ(back[1].veil_sign, 3.25);
  EXPECT_NEAR(back[0].contrast, rows[0].contrast, 1e-8 * rows[0].contrast);
  EXPECT_EQ(back[1].reason, rows[1].reason);
  EXPECT_EQ(rowsToCsv(back), csv);
  // A metric the row lacks is an empty cell, not a placeholder (row 0 has no veiling: its τ is not 1).
  const std::string line0 = csv.substr(csv.find('\n') + 1, csv.find('\n', csv.find('\n') + 1) - csv.find('\n') - 1);
  EXPECT_NE(line0.find(",0,,,,"), std::string::npos) << line0;  // has_veiling 0, veil_sign, veil_bg, transmittance
  EXPECT_FALSE(back[0].has_veiling);
  EXPECT_EQ(rowToJson(rows[0])["transmittance"], nullptr);
  EXPECT_EQ(rowToJson(rows[1])["veil_sign"], 3.25);
}

TEST(VisibilityRows, CsvErrorsNameLineAndField) {
  try {
    rowsFromCsv("time_s,route\nabc,r\n", "rows.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "rows.csv");
    EXPECT_EQ(e.field(), "line 2, time_s");
  }
  EXPECT_THROW(rowsFromCsv("time_s,bogus\n1,2\n", "rows.csv"), InputError);
  EXPECT_THROW(rowsFromCsv("time_s,route\n1\n", "rows.csv"), InputError);
}

TEST(VisibilityRows, JsonRoundTripAndNoNonFinite) {
  RowsFile f;
  f.study = {{"name", "corridor"}, {"threshold", 0.05}};
  f.rows = {row(0, 0, "EXIT-1", true, true), row(5, 1, "EXIT-1", true, false)};
  f.rows[0].k_mean = NAN;  // never written as NaN
  const nlohmann::json j = rowsToJson(f);
  EXPECT_EQ(j["format"], "smokevis-visibility-rows/1");
  EXPECT_EQ(j["rows"][0]["k_mean"], 0.0);
  const auto dir = std::filesystem::temp_directory_path() / "smokevis_rows_test";
  std::filesystem::create_directories(dir);
  writeRowsJson(f, (dir / "rows.json").string());
  const RowsFile b = readRowsJson((dir / "rows.json").string());
  ASSERT_EQ(b.rows.size(), 2u);
  EXPECT_EQ(b.study["name"], "corridor");
  EXPECT_EQ(b.rows[1].time_s, 5.0);
  EXPECT_FALSE(b.rows[1].rendered_visible);
  EXPECT_EQ(b.rows[1].frame_false_colour, f.rows[1].frame_false_colour);
  nlohmann::json bad = j;
  bad["rows"][1]["contrast"] = "high";
  try {
    rowsFromJson(bad, "rows.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "/rows/1/contrast");
  }
  // A number no double holds is the file's error, not an internal one.
  std::ofstream(dir / "huge.json") << R"({"format": "smokevis-visibility-rows/1", "rows": [{"c_factor": 1e999}]})";
  try {
    readRowsJson((dir / "huge.json").string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), (dir / "huge.json").string());
    EXPECT_NE(std::string(e.what()).find("malformed JSON"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(VisibilityRows, AsetAndFirstLoss) {
  // Two signs, two points, three times. Point 0 keeps EXIT-2 in view at t = 10 but loses both at 20;
  // point 1 loses both at 10 (rendered). Classic: nobody loses anything.
  std::vector<VisibilityRow> rows;
  for (double t : {0.0, 10.0, 20.0})
    for (int p : {0, 1}) {
      const bool r1 = t == 0;
      const bool r2 = t == 0 || (p == 0 && t == 10);
      rows.push_back(row(t, p, "EXIT-1", true, r1));
      rows.push_back(row(t, p, "EXIT-2", true, r2));
    }
  const auto aset = routePointAset(rows, true);
  ASSERT_EQ(aset.size(), 2u);
  EXPECT_EQ(aset[0].point, 0);
  ASSERT_TRUE(aset[0].aset_s.has_value());
  EXPECT_EQ(*aset[0].aset_s, 20.0);
  EXPECT_EQ(*aset[1].aset_s, 10.0);
  // The loss happened after the evaluated time before ASET, when the point still saw a sign.
  EXPECT_EQ(aset[0].seen_until_s, std::optional<double>(10.0));
  EXPECT_EQ(aset[1].seen_until_s, std::optional<double>(0.0));
  const auto route = routeAset(aset);
  ASSERT_EQ(route.size(), 1u);
  EXPECT_EQ(route[0].aset_s, std::optional<double>(10.0));
  EXPECT_EQ(route[0].seen_until_s, std::optional<double>(0.0));
  // Lost at the first evaluated time: no time before it to bracket the loss.
  std::vector<VisibilityRow> dark = {row(5.0, 0, "EXIT-1", true, false), row(15.0, 0, "EXIT-1", true, false)};
  const auto lost_at_once = routePointAset(dark, true);
  ASSERT_EQ(lost_at_once.size(), 1u);
  EXPECT_EQ(lost_at_once[0].aset_s, std::optional<double>(5.0));
  EXPECT_FALSE(lost_at_once[0].seen_until_s.has_value());
  const auto classic = routePointAset(rows, false);
  EXPECT_FALSE(classic[0].aset_s.has_value());
  const auto loss = firstLossPerSign(rows, true);
  ASSERT_EQ(loss.size(), 2u);
  EXPECT_EQ(loss[0].first, "EXIT-1");
  EXPECT_EQ(loss[0].second->time_s, 10.0);
  EXPECT_EQ(loss[0].second->point, 0);
  EXPECT_EQ(loss[1].second->time_s, 10.0);
  EXPECT_EQ(loss[1].second->point, 1);
  EXPECT_FALSE(firstLossPerSign(rows, false)[0].second.has_value());
}

}  // namespace
}  // namespace smokevis
