// The HTML report: expected sections, plots, embedded frames, summary wording, and no external
// references of any kind (it must open offline, attached to a fire-safety report).
#include "study/report.h"

#include <filesystem>
#include <fstream>
#include <regex>

#include <gtest/gtest.h>

#include "core/error.h"

namespace smokevis {
namespace {

namespace fs = std::filesystem;

// Smallest valid PNG: 1×1 grey (bytes of a real file, so the report's PNG check passes).
const unsigned char kPng1x1[] = {0x89, 0x50, 0x4E, 0x47, 0x0D, 0x0A, 0x1A, 0x0A, 0x00, 0x00, 0x00, 0x0D, 0x49, 0x48,
                                 0x44, 0x52, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x08, 0x00, 0x00, 0x00,
                                 0x00, 0x3A, 0x7E, 0x9B, 0x55, 0x00, 0x00, 0x00, 0x0A, 0x49, 0x44, 0x41, 0x54, 0x78,
                                 0x9C, 0x63, 0x68, 0x00, 0x00, 0x00, 0x82, 0x00, 0x81, 0x77, 0xCD, 0x72, 0xB6, 0x00,
                                 0x00, 0x00, 0x00, 0x49, 0x45, 0x4E, 0x44, 0xAE, 0x42, 0x60, 0x82};

std::vector<VisibilityRow> studyRows() {
  // EXIT-1 seen from 3 route points at t = 0..60 s; contrast decays with time, faster far away.
  std::vector<VisibilityRow> rows;
  for (int ti = 0; ti <= 6; ++ti)
    for (int p = 0; p < 3; ++p) {
      VisibilityRow r;
      r.time_s = 10.0 * ti;
      r.route = "corridor";
      r.point = p;
      r.position = {2.0f * p, 1.8f, 1.0f};
      r.sign = "EXIT-1";
      r.sign_type = "emitting";
      r.distance_m = 9.0 - 2.0 * p;
      r.has_classic = true;
      r.k_mean = 0.02 + 0.05 * ti;
      r.c_factor = 8;
      r.visibility_m = std::min(30.0, 8 / r.k_mean);
      r.classic_visible = r.visibility_m >= r.distance_m;
      r.has_rendered = true;
      r.rendered_valid = true;
      r.threshold = 0.05;
      r.l_bg = 20;
      r.contrast = 3.0 * std::exp(-r.k_mean * r.distance_m * 1.5);
      r.l_sign = r.l_bg * (1 + r.contrast);
      r.rendered_visible = r.contrast >= r.threshold;
      r.rendered_visibility_m = renderedVisibilityDistance(r.contrast, r.threshold, r.distance_m, r.k_mean);
      if (p == 0) r.frame_false_colour = "frames/t" + std::to_string(ti) + "_fc.png";
      rows.push_back(r);
    }
  return rows;
}

// One folder per test: ctest runs the tests of this file in parallel processes, and a shared
// folder was removed by one test while another wrote into it.
fs::path makeFolder() {
  const fs::path d = fs::temp_directory_path() /
                     ("smokevis_report_test_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
  fs::remove_all(d);
  fs::create_directories(d / "frames");
  for (int ti = 0; ti <= 6; ++ti) {
    std::ofstream f(d / "frames" / ("t" + std::to_string(ti) + "_fc.png"), std::ios::binary);
    f.write(reinterpret_cast<const char*>(kPng1x1), sizeof kPng1x1);
  }
  return d;
}

TEST(Report, Base64) {
  EXPECT_EQ(base64Encode(""), "");
  EXPECT_EQ(base64Encode("f"), "Zg==");
  EXPECT_EQ(base64Encode("fo"), "Zm8=");
  EXPECT_EQ(base64Encode("foo"), "Zm9v");
  EXPECT_EQ(base64Encode("foobar"), "Zm9vYmFy");
  EXPECT_EQ(base64Encode(std::string("\xff\x00\x10", 3)), "/wAQ");
  EXPECT_EQ(htmlEscape("<a href=\"x\">&'"), "&lt;a href=&quot;x&quot;&gt;&amp;&#39;");
}

TEST(Report, SummarySaysWhenEachSignIsLost) {
  const auto rows = studyRows();
  const auto s = plainLanguageSummary(rows);
  ASSERT_FALSE(s.empty());
  // Find the expected first rendered loss by hand.
  double t_loss = 1e9;
  int p_loss = -1;
  for (const auto& r : rows)
    if (!r.rendered_visible && (r.time_s < t_loss || (r.time_s == t_loss && r.point < p_loss)))
      t_loss = r.time_s, p_loss = r.point;
  char expect[128];
  std::snprintf(expect, sizeof expect, "Sign EXIT-1 is lost from route point %d at t = %g s", p_loss, t_loss);
  EXPECT_EQ(s[0].rfind(expect, 0), 0u) << s[0];
  EXPECT_NE(s[0].find("By the classic rule"), std::string::npos);
  bool aset = false;
  for (const auto& x : s) aset = aset || x.find("Route corridor (rendered contrast): ASET = ") == 0;
  EXPECT_TRUE(aset);
  // A sign that never drops out.
  auto clear = rows;
  for (auto& r : clear) r.rendered_visible = r.classic_visible = true;
  EXPECT_EQ(plainLanguageSummary(clear)[0].rfind("Sign EXIT-1 stays visible from every route point up to t = 60 s", 0), 0u);
}

TEST(Report, ContainsTheElementsAndNoExternalReferences) {
  const fs::path dir = makeFolder();
  RowsFile f;
  f.study = {{"name", "corridor <test>"}, {"method", "pt"}, {"spp", 64}, {"threshold", 0.05}};
  f.rows = studyRows();
  writeRowsJson(f, (dir / "rows.json").string());
  ReportInput in = reportInputFromFolder(dir.string());
  const std::string html = buildHtmlReport(in);

  for (const char* s : {"<!DOCTYPE html>", "<style>", "id=\"summary\"", "id=\"signs\"", "id=\"aset\"", "id=\"frames\"",
                        "id=\"method\"", "id=\"rows\"", "Visibility distance, sign EXIT-1",
                        "Rendered contrast |C|, sign EXIT-1", "ASET per route point", "threshold 0.05",
                        "data:image/png;base64,", "Sign EXIT-1 is lost from route point", "corridor &lt;test&gt;"})
    EXPECT_NE(html.find(s), std::string::npos) << s;
  // Three plots per study here: visibility + contrast for the sign, and ASET.
  size_t svgs = 0;
  for (size_t p = html.find("<svg"); p != std::string::npos; p = html.find("<svg", p + 1)) ++svgs;
  EXPECT_EQ(svgs, 3u);
  // The PNG bytes are embedded.
  const std::string b64 = base64Encode(std::string(reinterpret_cast<const char*>(kPng1x1), sizeof kPng1x1));
  EXPECT_NE(html.find(b64), std::string::npos);
  // Every table row is there (21 data rows + header).
  size_t trs = 0;
  const size_t rows_at = html.find("id=\"rows\"");
  for (size_t p = html.find("<tr", rows_at); p != std::string::npos; p = html.find("<tr", p + 1)) ++trs;
  EXPECT_EQ(trs, 22u);

  // Self-contained: no URL scheme, no script, no link/iframe/object, every src/href a data URI.
  for (const char* s : {"http:", "https:", "ftp:", "file:", "//", "<script", "<link", "<iframe", "<object", "<embed",
                        "@import", "url("})
    EXPECT_EQ(html.find(s), std::string::npos) << s;
  const std::regex attr("(src|href)\\s*=\\s*\"([^\"]*)\"");
  int srcs = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), attr); it != std::sregex_iterator(); ++it) {
    EXPECT_EQ((*it)[2].str().rfind("data:image/png;base64,", 0), 0u) << (*it)[0].str().substr(0, 80);
    ++srcs;
  }
  EXPECT_GT(srcs, 0);
  fs::remove_all(dir);
}

TEST(Report, MissingFramesAndCsvFolder) {
  const fs::path dir = makeFolder();
  auto rows = studyRows();
  rows[0].frame_false_colour = "frames/missing.png";
  writeRowsCsv(rows, (dir / "rows.csv").string());
  {
    std::ofstream s(dir / "study.json");
    s << R"({"name": "from csv"})";
  }
  const ReportInput in = reportInputFromFolder(dir.string());
  EXPECT_EQ(in.rows.size(), rows.size());
  EXPECT_EQ(in.study["name"], "from csv");
  const std::string html = buildHtmlReport(in);
  EXPECT_NE(html.find("frames/missing.png missing or not a PNG"), std::string::npos);
  EXPECT_EQ(html.find("src=\"frames/"), std::string::npos);
  writeHtmlReport(in, (dir / "report.html").string());
  EXPECT_GT(fs::file_size(dir / "report.html"), 1000u);
  fs::remove_all(dir);
  EXPECT_THROW(reportInputFromFolder(dir.string()), InputError);
}

TEST(Report, SvgPlotHandlesEmptyAndLogAxes) {
  PlotSpec p;
  p.title = "empty";
  EXPECT_NE(svgPlot(p).find("no data"), std::string::npos);
  PlotSpec l;
  l.title = "log";
  l.series = {PlotSeries{"a", {{0, 1.0}, {1, 0.1}, {2, NAN}, {3, 0.001}}}};
  l.log_y = true;
  l.hline = 0.05;
  const std::string s = svgPlot(l);
  EXPECT_EQ(s.find("nan"), std::string::npos);
  EXPECT_NE(s.find(">0.001<"), std::string::npos);
  EXPECT_NE(s.find(">1<"), std::string::npos);
}

// Rows carrying the Monte Carlo decision: the first loss is an indeterminate row (|C| above the
// threshold at face value, but not by 2 standard errors), which the summary must call lost and
// explain; a no-signal row likewise; the table shows σ_C and the decision.
TEST(Report, IndeterminateAndNoSignalRowsAreLostAndSaySo) {
  auto rows = studyRows();
  for (auto& r : rows) {
    r.noise_renders = 4;
    r.decision_z = 2;
    r.contrast_stderr = 0.01;
    r.rendered_decision = r.rendered_visible ? "visible" : "not_visible";
  }
  // Point 0 at t = 10 s: C = 0.06 ± 0.01, indeterminate (0.06 − 0.02 < 0.05).
  VisibilityRow* ind = nullptr;
  for (auto& r : rows)
    if (r.point == 0 && r.time_s == 10.0) ind = &r;
  ASSERT_NE(ind, nullptr);
  ind->contrast = 0.06;
  ind->rendered_visible = false;
  ind->rendered_decision = "indeterminate";
  ind->reason = "indeterminate: |C| = 0.06 within 2 standard errors (0.01) of the threshold";
  auto s = plainLanguageSummary(rows);
  EXPECT_EQ(s[0].rfind("Sign EXIT-1 is lost from route point 0 at t = 10 s (rendered contrast C = 0.06 ± 0.01 cannot "
                       "be told from the threshold 0.05 at 2 standard errors; counted as not visible)", 0),
            0u)
      << s[0];
  ind->rendered_decision = "no_signal";
  ind->contrast = 0;
  s = plainLanguageSummary(rows);
  EXPECT_NE(s[0].find("(no signal: sign and surround both render dark; counted as not visible)"), std::string::npos) << s[0];
  ind->rendered_decision = "indeterminate";
  ReportInput in;
  in.rows = rows;
  const std::string html = buildHtmlReport(in);
  EXPECT_NE(html.find("<th>σ<sub>C</sub></th>"), std::string::npos);
  EXPECT_NE(html.find(">indeterminate</td>"), std::string::npos);
  EXPECT_NE(html.find(">not visible</td>"), std::string::npos);
  EXPECT_NE(html.find("title=\"indeterminate: |C| = 0.06"), std::string::npos);
  // A sign that stays visible says by how many standard errors.
  for (auto& r : rows) r.rendered_visible = true, r.rendered_decision = "visible", r.classic_visible = true;
  EXPECT_EQ(plainLanguageSummary(rows)[0].rfind("Sign EXIT-1 stays visible from every route point up to t = 60 s "
                                                "(rendered contrast above the threshold by at least 2 standard errors).",
                                                0),
            0u);
}

}  // namespace
}  // namespace smokevis
