#pragma once
// Runs a study on a loaded scene: the frames in chronological order through renderWithMethod(),
// one CacheState carried across them (and across studies, in the daemon), each frame's files
// written atomically (temporary name, fsync, rename) before it is reported, then study_stats.json.
// Cancellation is polled between frames and inside each render through the progress callback.
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cache/render_methods.h"
#include "core/geometry.h"
#include "core/scene.h"
#include "study/study.h"

namespace smokevis {

struct FrameSpec {
  int index = 0;
  double time = 0;
  Camera camera;
  std::string stem;  // frameStem(index, time)
};

// Throws InputError (field /method) unless `method` is one this build renders.
void checkMethod(const std::string& method, const std::string& file);

// The frames of a study on a scene, chronological.
std::vector<FrameSpec> planFrames(const Study& study, const Scene& scene);

struct FrameOutput {
  int index = 0;
  double time = 0;
  int width = 0, height = 0;
  std::vector<std::string> files;  // names inside the output directory, in write order
  nlohmann::json stats;            // index, time, seconds, method stats, luminance summary, files
};

struct StudyProgress {
  int frames_total = 0;
  int frames_done = 0;    // including frames skipped because they were already done
  int frame_index = -1;   // the frame being rendered (-1 between frames)
  double frame_fraction = 0;
  double fraction = 0;    // of the whole study
  double elapsed_seconds = 0;
  double eta_seconds = -1;
};

struct StudyRunOptions {
  std::string out_dir;  // created if missing
  std::string method;   // "" = the study's
  int threads = 0;      // 0 = all cores
  // Frames already finished by an earlier run (the daemon's journal): not rendered again; their
  // stats go into study_stats.json as they are.
  std::map<int, nlohmann::json> done;
  // The daemon's count of this job's starts (> 1: resumed after a restart); > 0 is recorded as
  // `attempts` in study_stats.json. 0 (in-process runs): not recorded.
  int attempts = 0;
  // Return false to cancel. Called between frames and during each frame (rate-limited by the renderer).
  std::function<bool(const StudyProgress&)> progress;
  // Called once per rendered frame, after its files are durably on disk.
  std::function<void(const FrameOutput&)> on_frame;
};

struct StudyRunResult {
  bool cancelled = false;
  std::vector<FrameOutput> frames;  // the frames rendered by this run
  nlohmann::json stats;             // what study_stats.json holds
};

// Throws InputError for a bad method or camera; std::exception for I/O failures.
StudyRunResult runStudy(const Study& study, const Scene& scene, const RayTracer& tracer, CacheState* cache,
                        const StudyRunOptions& options);

// Writes `bytes`-producing callback output atomically: `write(tmp_path)`, fsync, rename to path,
// fsync the directory. Used for every result file so a crash never leaves a half-written frame
// under its final name.
void writeFileAtomically(const std::string& path, const std::function<void(const std::string& tmp)>& write);
void writeTextAtomically(const std::string& path, const std::string& text);

// Single-channel float EXR with the luminance (cd/m^2) in channel "Y".
void writeLuminanceExr(const std::vector<float>& luminance, int width, int height, const std::string& path);

}  // namespace smokevis
