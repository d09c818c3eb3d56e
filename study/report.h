#pragma once
// The visibility report: one self-contained HTML file (inline CSS, inline SVG plots, images as
// base64 data URIs, no script and no external reference), the thing an engineer attaches to a
// fire-safety report. It shows, from the rows of a study (study/visibility_rows.h):
//   * a plain-language summary ("Sign EXIT-1 is lost from route point 3 at t = 45 s ..."),
//   * per sign: visibility distance against time (classic V = min(C/K̄, V_max) and the rendered
//     Jin-equivalent distance side by side, with the distance to the sign) and rendered contrast
//     against time (with the threshold),
//   * ASET along the route (first time each point sees no sign, both metrics),
//   * key frames (false-colour luminance with legend, and the preview),
//   * the method and parameters (the study metadata), and the table of rows.
// Used by `smokevis report DIR` (client/cmd_report.cpp), the daemon and in-process studies.
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "study/visibility_rows.h"

namespace smokevis {

struct ReportInput {
  std::string title = "smokevis visibility study";
  nlohmann::json study = nlohmann::json::object();  // metadata, shown under "Method and parameters"
  std::vector<VisibilityRow> rows;
  std::string base_dir;  // frame paths in the rows are relative to it (empty = as given)
  int max_key_frames = 8;
  int max_table_rows = 2000;
  int max_plot_points = 4;  // route points drawn per plot (evenly spread along the route)
};

// The whole report.
std::string buildHtmlReport(const ReportInput& input);
// buildHtmlReport to a file; throws InputError if it cannot be written.
void writeHtmlReport(const ReportInput& input, const std::string& path);

// Study output folder -> report input: rows from DIR/rows.json (with its "study" metadata) or, if
// absent, DIR/rows.csv (metadata then from DIR/study.json if present). Frames resolve against DIR.
// Throws InputError naming the folder if neither rows file exists.
ReportInput reportInputFromFolder(const std::string& dir);

// Sentences of the summary, most important first.
std::vector<std::string> plainLanguageSummary(const std::vector<VisibilityRow>& rows);

// ---- building blocks (exposed for tests and other reports) ----
std::string base64Encode(const std::string& bytes);
std::string htmlEscape(const std::string& s);

struct PlotSeries {
  std::string label;
  std::vector<std::pair<double, double>> xy;  // sorted by x; non-finite points are skipped
  std::string colour = "#0072B2";
  bool dashed = false, dotted = false, markers = true;
};
struct PlotSpec {
  std::string title, x_label, y_label;
  std::vector<PlotSeries> series;
  bool log_y = false;                 // log10 axis (values <= 0 are clamped to the lowest decade)
  std::optional<double> hline;        // a horizontal reference line (e.g. the threshold contrast)
  std::string hline_label;
  int width = 600, height = 300;
};
// An inline <svg> element (no xmlns attribute needed inside HTML5).
std::string svgPlot(const PlotSpec& spec);

}  // namespace smokevis
