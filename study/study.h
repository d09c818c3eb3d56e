#pragma once
// A study ("format": "smokevis-study/1", docs/study-format.md): which scene, how the camera moves
// over simulation time, which instants to render, with which method and accuracy, and what to
// write. Parsed and validated completely up front: every error is an InputError naming the study
// file and the JSON path (e.g. /camera/keys/2/position). Used by the in-process client and by the
// daemon (which receives the same JSON with the scene named by id).
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cache/render_methods.h"
#include "core/camera.h"
#include "core/vecmath.h"

namespace smokevis {

inline constexpr const char* kStudyFormat = "smokevis-study/1";

// The scene a study renders: a scene JSON path (resolved against the study file's directory) or
// the id of a scene the daemon holds. Exactly one is set.
struct SceneRef {
  std::string path;  // absolute or relative to the current directory after resolution
  std::string id;
};

// One key of a camera path. forward is a unit vector (from look_at - position or direction).
// vfov_degrees < 0 = the scene camera's.
struct CameraKey {
  double t = 0;
  Vec3 position;
  Vec3 forward{0, 0, 1};
  Vec3 up{0, 1, 0};
  float vfov_degrees = -1;
};

// No keys = the scene's camera. One key = a fixed camera. Several = keyed over time, linearly
// interpolated (positions and vfov linearly; forward and up by normalised linear interpolation),
// held constant before the first and after the last key.
struct CameraPath {
  std::vector<CameraKey> keys;
  // The camera at simulation time t with the study's resolution (width/height > 0) or the scene's.
  Camera at(double t, const Camera& scene_camera, int width, int height) const;
};

struct StudyOutputs {
  bool exr = true;        // spectral EXR (Fichet layout) + Y + RGB: <stem>.exr
  bool luminance = true;  // luminance (cd/m^2) single-channel EXR: <stem>_luminance.exr
  bool png = true;        // tone-mapped sRGB preview: <stem>.png
  bool stats = true;      // study_stats.json
  double png_exposure = std::numeric_limits<double>::quiet_NaN();  // stops; NaN = auto
};

// Optional: a visibility study (METHOD.md §5, docs/visibility-rendered.md) run after the frames
// when the study names signs and routes: "visibility": {"signs_routes": FILE | {...}, ...}
// (docs/study-format.md). The runner writes rows.csv, rows.json, report.html and frames/ into the
// output folder (study/visibility_study.h, runStudyVisibility).
struct StudyVisibility {
  bool enabled = false;
  nlohmann::json signs_routes;    // the smokevis-signs-routes/1 document, inlined and validated
  std::string signs_routes_file;  // where it came from (for messages)
  bool signs_routes_inline = false;  // given in the study itself (signs_routes_file: "<study> /visibility/signs_routes")
  bool rendered = true;           // the rendered metric for signs that name a scene object
  double threshold = 0.05;        // δ_c, rendered visible iff |C| >= δ_c
  int spp = 0;                    // per sign view; 0 = the study's spp
  int width = 64, height = 64;    // sign-view image
  bool veiling = false;           // veiling-luminance estimate (extra paths per mask pixel)
  bool frames = true;             // false-colour and preview PNG per row
  bool exr = false;               // spectral EXR per row
};

struct Study {
  std::string file;      // where it came from (for messages)
  std::string base_dir;  // directory relative paths resolve against
  std::string name;
  SceneRef scene;
  CameraPath camera;
  std::vector<double> times;  // strictly increasing, >= 0 (s)
  std::string method = "pt";
  CacheParams params;
  int spp = 16;
  int edge_spp = -1;  // camera samples at emitters' outlines (RenderSettings::edge_spp; -1 automatic)
  uint64_t seed = 0;
  int width = 0, height = 0;  // 0 = the scene camera's resolution
  StudyOutputs outputs;
  StudyVisibility visibility;
};

// Limits the caller enforces (the daemon passes its configured limits; the CLI the defaults).
struct StudyLimits {
  int max_width = 8192, max_height = 8192;
  int max_spp = 1 << 20;
  size_t max_frames = 100000;
};

Study parseStudy(const nlohmann::json& j, const std::string& file, const std::string& base_dir,
                 const StudyLimits& limits = {});
Study parseStudyText(const std::string& text, const std::string& file, const std::string& base_dir,
                     const StudyLimits& limits = {});
Study loadStudy(const std::string& path, const StudyLimits& limits = {});

// The study as a canonical smokevis-study/1 document (what the client sends to the daemon, with
// the scene replaced by {"id": ...}). parseStudy(studyToJson(s)) == s.
nlohmann::json studyToJson(const Study& s);

// File-name stem of frame `index` at time t: frame_0003_t012.500 (sorts chronologically).
std::string frameStem(int index, double time);

}  // namespace smokevis
