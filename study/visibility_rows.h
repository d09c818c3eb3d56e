#pragma once
// One row per (time, route point, sign) with both visibility metrics side by side, and its CSV/JSON
// files — the table a study writes (rows.csv, rows.json) and `smokevis report` reads back.
//
//   classic  (Jin / FDSVisMap, study/visibility_classic.h): path-averaged extinction K̄ along the line
//            of sight, V = min(C / K̄, V_max), visible iff V >= distance and the line of sight is free;
//   rendered (study/visibility_rendered.h): L_sign, L_bg (cd/m²), Weber contrast C_W and its Monte
//            Carlo standard error σ, decided visible iff |C_W| − z σ >= δ_c (not visible iff
//            |C_W| + z σ < δ_c, otherwise indeterminate, which counts as not visible); veiling
//            luminance; and a Jin-equivalent distance (renderedVisibilityDistance).
//
// ASET per route point (FDSVisMap): the first time at which the point sees none of the signs.
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/vecmath.h"

namespace smokevis {

struct VisibilityRow {
  double time_s = 0;
  std::string route = "route";
  int point = 0;             // index of the observer position along the route
  Vec3 position;             // observer eye, world metres
  std::string sign;          // sign id
  std::string sign_type;     // "emitting" | "reflecting"
  double distance_m = 0;     // eye -> sign centre

  // Classic.
  bool has_classic = false;
  double k_mean = 0;         // path-averaged extinction K̄, 1/m
  double c_factor = 0;       // C (8 emitting, 3 reflecting)
  double visibility_m = 0;   // min(C / K̄, V_max)
  bool obstructed = false;   // line of sight blocked or outside the sign's viewing angle
  bool classic_visible = false;

  // Rendered.
  bool has_rendered = false;
  bool rendered_valid = false;  // sign and surround resolved in the image
  double l_sign = 0, l_bg = 0;  // cd/m²
  double contrast = 0, contrast_stderr = 0;  // Weber contrast and its Monte Carlo standard error
  double threshold = 0.05;
  bool rendered_visible = false;      // rendered_decision == "visible"
  std::string rendered_decision;      // visible | not_visible | indeterminate | no_signal | invalid
                                      // ("" in rows files written before the decision existed)
  double decision_z = 0;              // z: |C| had to clear the threshold by z standard errors
  int noise_renders = 0;              // independent renders behind contrast_stderr
  bool has_veiling = false;
  double veil_sign = 0, veil_bg = 0;  // veiling luminance over the sign / surround masks, cd/m²
  double transmittance = 1;           // luminance-weighted τ eye -> sign
  double rendered_visibility_m = 0;   // Jin-equivalent distance from the rendered contrast
  std::string reason;                 // why rendered_valid is false, or why indeterminate / no signal

  // Frames (paths relative to the study output folder; empty = none).
  std::string frame_false_colour, frame_preview, frame_exr;

  bool visible(bool rendered) const { return rendered ? (has_rendered && rendered_visible) : (has_classic && classic_visible); }
};

// Jin-equivalent visibility distance from a rendered contrast (an extrapolation, documented in
// docs/visibility-rendered.md): if contrast decays as Koschmieder's C(s) = C·exp(−K̄ (s − d)) beyond
// the observer's distance d, it falls to the threshold δ_c at s = d + ln(|C|/δ_c)/K̄. Clamped to
// [0, v_max]; with K̄ <= 0 it is v_max if |C| >= δ_c, else 0.
double renderedVisibilityDistance(double contrast, double threshold, double distance_m, double k_mean,
                                  double v_max = 30.0);

struct ClassicRow;  // study/visibility_classic.h
// A row with the classic columns of `c` (the rendered ones empty; fill them with
// fillRenderedColumns, study/sign_view.h).
VisibilityRow visibilityRowFromClassic(const ClassicRow& c);
std::vector<VisibilityRow> visibilityRowsFromClassic(const std::vector<ClassicRow>& rows);

struct RowsFile {
  nlohmann::json study = nlohmann::json::object();  // metadata: name, scene, method, parameters...
  std::vector<VisibilityRow> rows;
};

// CSV: one header line (the column names of VisibilityRow, csvColumns()), then one line per row;
// booleans 0/1, numbers with 9 significant digits, strings quoted when they contain , or ".
void writeRowsCsv(const std::vector<VisibilityRow>& rows, const std::string& path);
std::string rowsToCsv(const std::vector<VisibilityRow>& rows);
const std::vector<std::string>& csvColumns();
// JSON: {"format": "smokevis-visibility-rows/1", "study": {...}, "rows": [{...}, ...]}.
void writeRowsJson(const RowsFile& file, const std::string& path);
nlohmann::json rowsToJson(const RowsFile& file);
nlohmann::json rowToJson(const VisibilityRow& row);

// Readers (for `smokevis report`). Throw InputError naming the file, line/JSON path and field.
RowsFile readRowsJson(const std::string& path);
RowsFile rowsFromJson(const nlohmann::json& j, const std::string& file);
std::vector<VisibilityRow> readRowsCsv(const std::string& path);
std::vector<VisibilityRow> rowsFromCsv(const std::string& text, const std::string& file);

// ---- aggregation ----
struct PointAset {
  std::string route;
  int point = 0;
  Vec3 position;
  std::optional<double> aset_s;  // first time no sign is visible; nullopt = never lost
  // The evaluated time before aset_s, when the point still saw a sign: the loss happened in
  // (seen_until_s, aset_s] — the study's instants bracket it, they do not pin it. nullopt when the
  // point saw no sign at its first evaluated time already (or was never lost).
  std::optional<double> seen_until_s;
};
// Per (route, point), by the rendered or the classic metric (rows lacking that metric are ignored);
// sorted by route id, then point.
std::vector<PointAset> routePointAset(const std::vector<VisibilityRow>& rows, bool rendered);

// The one ASET computation behind routePointAset and classicPointAset (visibility_classic.h): from
// n rows, `sample(i, s)` fills row i's (route, point, position, time, visible) and returns false to
// skip it. A point's ASET is its first time at which no row of that time is visible; points in
// order of first appearance.
struct AsetSample {
  std::string route;
  int point = 0;
  Vec3 position;
  double time_s = 0;
  bool visible = false;
};
std::vector<PointAset> pointAsetFromSamples(size_t n, const std::function<bool(size_t, AsetSample&)>& sample);
// Earliest point ASET per route (nullopt if no point ever loses every sign), in route order of
// first appearance, with that point's seen_until_s (the loss lies in (seen_until_s, aset_s]).
struct RouteAset {
  std::string route;
  std::optional<double> aset_s, seen_until_s;
};
std::vector<RouteAset> routeAset(const std::vector<PointAset>& points);
// The one-line answer the clients print for a route: "ASET 20.02 s (...; all saw one at 10.03 s, so
// the loss lies between the two)", or that it is lost at the first time already, or never lost.
std::string asetLine(const std::optional<double>& aset_s, const std::optional<double>& seen_until_s);
// A time that may be absent, as JSON: the number or null.
inline nlohmann::json optionalJson(const std::optional<double>& t) { return t ? nlohmann::json(*t) : nlohmann::json(); }

struct SignLoss {
  std::string sign, route;
  int point = 0;
  double time_s = 0;
};
// For each sign: the earliest (time, point) at which it is not visible from a route point, by the
// metric; nullopt if never. One entry per sign in order of first appearance.
std::vector<std::pair<std::string, std::optional<SignLoss>>> firstLossPerSign(const std::vector<VisibilityRow>& rows,
                                                                              bool rendered);

}  // namespace smokevis
