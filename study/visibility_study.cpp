#include "study/visibility_study.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>

#include "core/error.h"
#include "core/media.h"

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

  size_t views_total = 0, views_done = 0;
  for (const VisibilityRow& row : result.rows) views_total += surfaces.count(row.sign);
  for (VisibilityRow& row : result.rows) {
    const auto it = surfaces.find(row.sign);
    if (it == surfaces.end()) continue;
    if (p.progress && !p.progress(views_done, views_total)) {
      result.cancelled = true;
      return result;
    }
    ++views_done;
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
  file.study["decision_z"] = p.view.contrast.decision_z;
  file.study["noise_renders"] = p.view.noise_renders;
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

void checkSignObjects(const Study& study, const Scene& scene) {
  const StudyVisibility& v = study.visibility;
  if (!v.enabled || !v.rendered) return;
  const SignsRoutes sr = parseSignsRoutes(v.signs_routes, v.signs_routes_file);
  const std::string& file = v.signs_routes_inline ? study.file : v.signs_routes_file;
  for (size_t i = 0; i < sr.signs.size(); ++i) {
    if (sr.signs[i].object.empty()) continue;
    const std::string field = "/signs/" + std::to_string(i) + "/object";
    try {
      signSurfaceFromScene(scene, sr.signs[i].object, field);
    } catch (const InputError& e) {
      // The message without its "<scene file>: <field>: " (the daemon's copy of the scene means
      // nothing to the user): the error is in the signs, the scene is named by its name.
      std::string msg = e.message();
      const std::string the_scene = "in the scene", named = "in scene '" + scene.name + "'";
      if (const auto p = msg.find(the_scene); p != std::string::npos && !scene.name.empty())
        msg.replace(p, the_scene.size(), named);
      throw InputError(file, (v.signs_routes_inline ? "/visibility/signs_routes" : "") + field, msg);
    }
  }
}

ExtinctionFn sceneExtinction(const Scene& scene) {
  return [&scene](const Vec3& p, double t) {
    float k = 0;
    for (const auto& m : scene.media) k += m->referenceExtinction(p, float(t));
    return k;
  };
}

nlohmann::json runStudyVisibility(const Study& study, const Scene& scene, const RayTracer& tracer, CacheState* cache,
                                  const std::string& out_dir, int threads, const std::function<bool()>& keep_going) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const StudyVisibility& v = study.visibility;
  const SignsRoutes sr = parseSignsRoutes(v.signs_routes, v.signs_routes_file);
  VisibilityStudyParams p;
  p.out_dir = out_dir;
  p.classic = sr.params;
  p.rendered = v.rendered;
  p.view.width = v.width;
  p.view.height = v.height;
  p.view.up = scene.camera.up;
  p.view.method = study.method == "aric-perframe" ? "aric" : study.method;  // sign views are single renders
  p.view.cache = study.params;
  p.view.settings.spp = v.spp > 0 ? v.spp : study.spp;
  p.view.settings.seed = study.seed;
  p.view.settings.threads = threads;
  p.view.contrast.threshold = v.threshold;
  p.view.veiling = v.veiling;
  p.write_frames = v.frames;
  p.write_exr = v.exr;
  p.study = {{"name", study.name},
             {"study_file", study.file},
             {"scene", study.scene.path.empty() ? study.scene.id : study.scene.path},
             {"signs_routes", v.signs_routes_file},
             {"extinction", "scene media, reference wavelength"}};
  p.report_title = "Visibility: " + study.name;
  if (keep_going) p.progress = [&](size_t, size_t) { return keep_going(); };
  const VisibilityStudyResult r =
      runVisibilityStudy(scene, tracer, sr.signs, sr.routes, study.times, sceneExtinction(scene), p, cache);
  if (r.cancelled) return nullptr;

  namespace fs = std::filesystem;
  // route_aset_s: route -> metric -> ASET (null: never lost); route_aset_seen_until_s: the evaluated
  // instant before it, when every point still saw a sign (the loss lies in between).
  nlohmann::json aset = nlohmann::json::object(), seen_until = nlohmann::json::object();
  for (const bool rendered : {false, true})
    for (const RouteAset& a : routeAset(routePointAset(r.rows, rendered))) {
      aset[a.route][rendered ? "rendered" : "classic"] = optionalJson(a.aset_s);
      seen_until[a.route][rendered ? "rendered" : "classic"] = optionalJson(a.seen_until_s);
    }
  return {{"rows", r.rows.size()},
          {"signs", sr.signs.size()},
          {"routes", sr.routes.size()},
          {"times", study.times.size()},
          {"rows_csv", fs::path(r.rows_csv).filename().string()},
          {"rows_json", fs::path(r.rows_json).filename().string()},
          {"report", fs::path(r.report_html).filename().string()},
          {"route_aset_s", aset},
          {"route_aset_seen_until_s", seen_until},
          {"seconds", std::chrono::duration<double>(clock::now() - t0).count()}};
}

}  // namespace smokevis
