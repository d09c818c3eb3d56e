#pragma once
// A whole visibility study in one call, for the study runner (daemon and in-process) and tests:
// classic rows for every (time, route point, sign) (study/visibility_classic.h), the rendered
// view of every sign that names its scene object (study/sign_view.h), the frames, rows.csv,
// rows.json and report.html in the output folder (docs/visibility-rendered.md, "Study output
// folder").
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "study/report.h"
#include "study/study.h"
#include "study/sign_view.h"
#include "study/visibility_classic.h"

namespace smokevis {

struct VisibilityStudyParams {
  std::string out_dir;                // created if missing
  nlohmann::json study = nlohmann::json::object();  // metadata for rows.json and the report
  ClassicParams classic;
  bool rendered = true;               // render signs with an `object`
  SignViewParams view;                // settings.time is set per row
  bool write_frames = true;
  bool write_exr = true;
  // Frame colours: a fixed range for the whole study; with auto_range the first rendered frame's
  // range is used for all later ones, so colours compare across times.
  FalseColourParams false_colour;
  std::string report_title;           // "" = from study["name"]
  // Polled between sign views with (views done, views total); return false to cancel (then no
  // rows, CSV or report are written).
  std::function<bool(size_t, size_t)> progress;
};

struct VisibilityStudyResult {
  std::vector<VisibilityRow> rows;
  std::string rows_csv, rows_json, report_html;  // paths written
  bool cancelled = false;
};

VisibilityStudyResult runVisibilityStudy(const Scene& scene, const RayTracer& tracer, const std::vector<Sign>& signs,
                                         const std::vector<Route>& routes, const std::vector<double>& times,
                                         const ExtinctionFn& K, const VisibilityStudyParams& params,
                                         CacheState* cache = nullptr);

// The classic metric's K(p, t) from a scene: the sum over its media of the extinction at the
// media's reference wavelength (Medium::referenceExtinction, 1/m; 0 outside every medium).
ExtinctionFn sceneExtinction(const Scene& scene);

// The visibility part of a study (Study::visibility, docs/study-format.md), called by runStudy()
// after the frames: signs and routes from the study, K from the scene's media, the rendered views
// with the study's method and seed, the scene camera's up, `threads` workers; rows.csv, rows.json,
// report.html and frames/ in out_dir. Returns the summary for study_stats.json ("visibility":
// rows, files, seconds, ASET per route by both metrics), or null if `keep_going` cancelled it.
nlohmann::json runStudyVisibility(const Study& study, const Scene& scene, const RayTracer& tracer, CacheState* cache,
                                  const std::string& out_dir, int threads, const std::function<bool()>& keep_going);

// A visibility study rendering its signs: every sign that names an `object` names one of `scene`
// with area. Throws InputError naming the signs-and-routes file and /signs/<i>/object (or, for
// signs and routes inlined in the study, the study and /visibility/signs_routes/signs/<i>/object).
// planFrames() calls it, so the daemon refuses such a study at submit and the in-process runner
// before rendering.
void checkSignObjects(const Study& study, const Scene& scene);

// "t000012.5_corridor_p3_EXIT-1": a file-name-safe stem for a row's frames.
std::string rowFrameStem(const VisibilityRow& row);

}  // namespace smokevis
