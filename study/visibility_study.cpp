#include "study/visibility_study.h"

#include <cctype>
#include <cstdio>
#include <filesystem>
#include <map>

#include "core/error.h"

namespace smokevis {

std::string rowFrameStem(const VisibilityRow& row) {
  char t[32];
  std::snprintf(t, sizeof t, "t%08.2f", row.time_s);
  std::string s = std::string(t) + "_" + row.route + "_p" + std::to_string(row.point) + "_" + row.sign;
  for (char& c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) c = '_';
  return s;
}

VisibilityStudyResult runVisibilityStudy(const Scene& scene, const RayTracer& tracer, const std::vector<Sign>& signs,
                                         const std::vector<Route>& routes, const std::vector<double>& times,
                                         const ExtinctionFn& K, const VisibilityStudyParams& p, CacheState* cache) {
  namespace fs = std::filesystem;
  if (p.out_dir.empty()) throw InputError("", "out_dir", "a visibility study needs an output folder");
  std::error_code ec;
  fs::create_directories(p.out_dir, ec);
  if (ec) throw InputError(p.out_dir, "", "cannot create the output folder: " + ec.message());

  VisibilityStudyResult result;
  const std::vector<ClassicRow> classic =
      classicVisibility(signs, routes, times, K, lineOfSight(tracer), p.classic);
  result.rows = visibilityRowsFromClassic(classic);

  std::map<std::string, const Sign*> sign_of;
  for (const Sign& s : signs) sign_of[s.id] = &s;
  std::map<std::string, SignSurface> surfaces;
  FalseColourParams fc = p.false_colour;
  if (p.rendered)
    for (size_t i = 0; i < signs.size(); ++i)
      if (!signs[i].object.empty())
        surfaces[signs[i].id] = signSurfaceFromScene(scene, signs[i].object, "/signs/" + std::to_string(i) + "/object");

  for (VisibilityRow& row : result.rows) {
    const auto it = surfaces.find(row.sign);
    if (it == surfaces.end()) continue;
    SignViewParams vp = p.view;
    vp.settings.time = float(row.time_s);
    const SignView view = renderSignView(scene, tracer, it->second, row.position, vp, cache);
    fillRenderedColumns(row, view, p.classic.v_max);
    if (p.write_frames) {
      if (fc.auto_range) {  // fix the range on the first frame
        fc.range = autoLogRange(view.luminance);
        fc.auto_range = false;
      }
      setFrameColumns(row, writeSignViewFrames(view, p.out_dir, rowFrameStem(row), fc, p.write_exr));
    }
  }

  RowsFile file;
  file.study = p.study;
  file.study["threshold"] = p.view.contrast.threshold;
  file.study["method"] = p.view.method;
  file.study["spp"] = p.view.settings.spp;
  file.study["image"] = std::to_string(p.view.width) + "x" + std::to_string(p.view.height);
  file.study["v_max_m"] = p.classic.v_max;
  if (p.write_frames) file.study["false_colour_cd_m2"] = {fc.range.lo, fc.range.hi};
  file.rows = result.rows;
  result.rows_csv = (fs::path(p.out_dir) / "rows.csv").string();
  result.rows_json = (fs::path(p.out_dir) / "rows.json").string();
  result.report_html = (fs::path(p.out_dir) / "report.html").string();
  writeRowsCsv(result.rows, result.rows_csv);
  writeRowsJson(file, result.rows_json);
  ReportInput in = reportInputFromFolder(p.out_dir);
  if (!p.report_title.empty()) in.title = p.report_title;
  writeHtmlReport(in, result.report_html);
  return result;
}

}  // namespace smokevis
