#pragma once
// A whole visibility study in one call, for the study runner (daemon and in-process) and tests:
// classic rows for every (time, route point, sign) (study/visibility_classic.h), the rendered
// view of every sign that names its scene object (study/sign_view.h), the frames, rows.csv,
// rows.json and report.html in the output folder (docs/visibility-rendered.md, "Study output
// folder").
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "study/report.h"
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
};

struct VisibilityStudyResult {
  std::vector<VisibilityRow> rows;
  std::string rows_csv, rows_json, report_html;  // paths written
};

VisibilityStudyResult runVisibilityStudy(const Scene& scene, const RayTracer& tracer, const std::vector<Sign>& signs,
                                         const std::vector<Route>& routes, const std::vector<double>& times,
                                         const ExtinctionFn& K, const VisibilityStudyParams& params,
                                         CacheState* cache = nullptr);

// "t000012.5_corridor_p3_EXIT-1": a file-name-safe stem for a row's frames.
std::string rowFrameStem(const VisibilityRow& row);

}  // namespace smokevis
