#include "study/study_runner.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>
#include <spdlog/spdlog.h>

#include "core/error.h"
#include "core/film.h"
#include "study/visibility_study.h"

namespace smokevis {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

void fsyncPath(const std::string& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

json luminanceSummary(const std::vector<float>& y) {
  if (y.empty()) return json::object();
  std::vector<float> s = y;
  double sum = 0;
  for (float v : s) sum += v;
  const size_t k = std::min(s.size() - 1, size_t(std::floor(0.99 * double(s.size() - 1))));
  std::nth_element(s.begin(), s.begin() + long(k), s.end());
  const float p99 = s[k];
  const auto [mn, mx] = std::minmax_element(y.begin(), y.end());
  return {{"min_cd_m2", *mn}, {"mean_cd_m2", sum / double(y.size())}, {"max_cd_m2", *mx}, {"p99_cd_m2", p99}};
}

// Sums the numeric method stats over frames (records_created, rays, ...) for the study summary.
void accumulate(json& total, const json& frame_stats) {
  if (!frame_stats.is_object()) return;
  for (auto it = frame_stats.begin(); it != frame_stats.end(); ++it) {
    if (!it.value().is_number() || it.key() == "wall_seconds") continue;
    const double v = it.value().get<double>();
    total[it.key()] = (total.contains(it.key()) ? total[it.key()].get<double>() : 0.0) + v;
  }
}

}  // namespace

void writeFileAtomically(const std::string& path, const std::function<void(const std::string&)>& write) {
  const fs::path p(path);
  const std::string tmp = (p.parent_path() / ("." + p.filename().string() + ".part")).string();
  write(tmp);
  fsyncPath(tmp, false);
  fs::rename(tmp, p);
  fsyncPath(p.parent_path().empty() ? "." : p.parent_path().string(), true);
}

void writeTextAtomically(const std::string& path, const std::string& text) {
  writeFileAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) throw std::runtime_error("cannot write " + tmp);
  });
}

void writeLuminanceExr(const std::vector<float>& luminance, int width, int height, const std::string& path) {
  Imf::Header header(width, height);
  header.channels().insert("Y", Imf::Channel(Imf::FLOAT));
  Imf::OutputFile file(path.c_str(), header);
  Imf::FrameBuffer fb;
  fb.insert("Y", Imf::Slice(Imf::FLOAT, (char*)luminance.data(), sizeof(float), sizeof(float) * size_t(width)));
  file.setFrameBuffer(fb);
  file.writePixels(height);
}

// The rendering methods plus the study-only "aric-perframe": ARIC with a fresh cache at every frame,
// the baseline the spatio-temporal cache is compared with (issue 8; METHOD.md §4).
static std::vector<std::string> studyMethods() {
  auto m = availableMethods();
  m.push_back("aric-perframe");
  return m;
}

void checkMethod(const std::string& method, const std::string& file) {
  const auto m = studyMethods();
  if (std::find(m.begin(), m.end(), method) != m.end()) return;
  std::string have;
  for (const auto& x : m) have += (have.empty() ? "" : ", ") + x;
  throw InputError(file, "/method", "unknown method '" + method + "'; available: " + have);
}

std::vector<FrameSpec> planFrames(const Study& study, const Scene& scene) {
  std::vector<FrameSpec> frames;
  for (size_t i = 0; i < study.times.size(); ++i) {
    FrameSpec f;
    f.index = int(i);
    f.time = study.times[i];
    f.camera = study.camera.at(f.time, scene.camera, study.width, study.height);
    f.stem = frameStem(f.index, f.time);
    if (f.camera.width <= 0 || f.camera.height <= 0)
      throw InputError(study.file, "/resolution", "the scene camera has no resolution; set [width, height]");
    frames.push_back(f);
  }
  checkSignObjects(study, scene);  // a visibility study's sign objects are in this scene: before any frame renders
  return frames;
}

StudyRunResult runStudy(const Study& study, const Scene& scene, const RayTracer& tracer, CacheState* cache,
                        const StudyRunOptions& opt) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const std::string method = opt.method.empty() ? study.method : opt.method;
  checkMethod(method, study.file);
  const std::vector<FrameSpec> frames = planFrames(study, scene);
  fs::create_directories(opt.out_dir);
  auto log = spdlog::get("study");
  if (!log) log = spdlog::default_logger();

  StudyRunResult result;
  StudyProgress prog;
  prog.frames_total = int(frames.size());
  double rendered_seconds = 0;
  int rendered = 0;
  auto elapsed = [&] { return std::chrono::duration<double>(clock::now() - t0).count(); };
  auto report = [&](int frame, double frac) -> bool {
    prog.frame_index = frame;
    prog.frame_fraction = frac;
    prog.elapsed_seconds = elapsed();
    prog.fraction = prog.frames_total ? (prog.frames_done + frac) / prog.frames_total : 1.0;
    const int remaining = prog.frames_total - prog.frames_done;
    if (rendered > 0)
      prog.eta_seconds = std::max(0.0, (remaining - frac) * rendered_seconds / rendered);
    else if (frac > 0.02)
      prog.eta_seconds = prog.elapsed_seconds / frac * (remaining - frac);
    else
      prog.eta_seconds = -1;
    return opt.progress ? opt.progress(prog) : true;
  };

  json frame_stats = json::array();
  json totals = json::object();

  // `aric` on smoke with keyframes: the spatio-temporal cache (issue 8). Pass 1 builds records over
  // every instant (also those already done, so that a resumed study renders the same frames); the
  // loop below is pass 2, each frame from the records alive at its time.
  const bool temporal = usesSpatioTemporalCache(method, scene);
  std::shared_ptr<CacheState> own_cache;
  CacheState* temporal_cache = cache;
  std::vector<json> build_stats;
  json temporal_summary;
  std::vector<StudyInstant> instants;
  auto frameSettings = [&](const FrameSpec& f) {
    RenderSettings rs;
    rs.spp = study.spp;
    rs.edge_spp = study.edge_spp;
    rs.seed = study.seed;
    rs.threads = opt.threads;
    rs.time = float(f.time);
    return rs;
  };
  if (temporal) {
    if (!temporal_cache) {
      own_cache = makeCacheState();
      temporal_cache = own_cache.get();
    }
    for (const FrameSpec& f : frames) instants.push_back({f.time, f.camera});
    const auto b0 = clock::now();
    build_stats = buildSpatioTemporal(
        scene, tracer, instants, frameSettings(frames.empty() ? FrameSpec{} : frames.front()), study.params,
        temporal_cache, [&](size_t i) { return report(frames[i].index, 0); }, &temporal_summary);
    if (build_stats.size() != frames.size()) result.cancelled = true;
    temporal_summary["build_seconds"] = std::chrono::duration<double>(clock::now() - b0).count();
    log->info("study {}: spatio-temporal build over {} instants: {} records in {:.2f} s", study.name, frames.size(),
              temporal_summary.value("records_total", 0), temporal_summary.value("build_seconds", 0.0));
  }

  for (size_t fi = 0; fi < frames.size() && !result.cancelled; ++fi) {
    const FrameSpec& f = frames[fi];
    if (auto it = opt.done.find(f.index); it != opt.done.end()) {
      ++prog.frames_done;
      frame_stats.push_back(it->second);
      if (it->second.contains("method_stats")) accumulate(totals, it->second["method_stats"]);
      continue;
    }
    if (!report(f.index, 0)) {
      result.cancelled = true;
      break;
    }
    const RenderSettings rs = frameSettings(f);
    std::atomic<bool> cancelled{false};
    std::mutex progress_mutex;  // the renderer may call back from several worker threads
    const auto f0 = clock::now();
    std::shared_ptr<CacheState> per_frame;  // aric-perframe: this frame's records only
    if (method == "aric-perframe") per_frame = makeCacheState();
    const ProgressCallback frame_progress = [&](double frac) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      if (cancelled || !report(f.index, std::clamp(frac, 0.0, 1.0))) cancelled = true;
      return !cancelled;
    };
    MethodResult mr;
    if (temporal) {
      mr = renderSpatioTemporal(scene, tracer, instants[fi], rs, study.params, temporal_cache, frame_progress);
      // This instant's share of the build pass (records created for it, reused, its build time).
      for (auto it = build_stats[fi].begin(); it != build_stats[fi].end(); ++it)
        if (it.key() != "time") mr.stats[it.key()] = it.value();
    } else {
      mr = renderWithMethod(per_frame ? "aric" : method, scene, tracer, f.camera, rs, study.params,
                            per_frame ? per_frame.get() : cache, frame_progress);
    }
    if (cancelled) {  // the partial image is discarded; the frame is rendered again on resume
      result.cancelled = true;
      break;
    }
    const double render_seconds = std::chrono::duration<double>(clock::now() - f0).count();

    FrameOutput out;
    out.index = f.index;
    out.time = f.time;
    out.width = mr.image.width;
    out.height = mr.image.height;
    const std::vector<float> lum = luminanceOf(mr.image);
    const fs::path dir(opt.out_dir);
    if (study.outputs.exr) {
      const std::string name = f.stem + ".exr";
      writeFileAtomically((dir / name).string(), [&](const std::string& tmp) { writeSpectralExr(mr.image, tmp); });
      out.files.push_back(name);
    }
    if (study.outputs.luminance) {
      const std::string name = f.stem + "_luminance.exr";
      writeFileAtomically((dir / name).string(),
                          [&](const std::string& tmp) { writeLuminanceExr(lum, out.width, out.height, tmp); });
      out.files.push_back(name);
    }
    if (study.outputs.png) {
      const std::string name = f.stem + ".png";
      writeFileAtomically((dir / name).string(), [&](const std::string& tmp) {
        writePng(mr.image, tmp, float(study.outputs.png_exposure));
      });
      out.files.push_back(name);
    }
    const double frame_seconds = std::chrono::duration<double>(clock::now() - f0).count();
    out.stats = {{"index", f.index},
                 {"time", f.time},
                 {"seconds", frame_seconds},
                 {"render_seconds", render_seconds},
                 {"width", out.width},
                 {"height", out.height},
                 {"files", out.files},
                 {"luminance", luminanceSummary(lum)},
                 {"method_stats", mr.stats}};
    accumulate(totals, mr.stats);
    frame_stats.push_back(out.stats);
    rendered_seconds += frame_seconds;
    ++rendered;
    ++prog.frames_done;
    log->info("study {}: frame {}/{} t={:.3f} s done in {:.2f} s", study.name, prog.frames_done, prog.frames_total,
              f.time, frame_seconds);
    if (opt.on_frame) opt.on_frame(out);
    result.frames.push_back(std::move(out));
  }
  // The visibility study, when the study names signs and routes (study/visibility_study.h).
  json visibility;
  if (!result.cancelled && study.visibility.enabled) {
    visibility = runStudyVisibility(study, scene, tracer, cache, opt.out_dir, opt.threads,
                                    [&] { return report(-1, 0); });
    result.cancelled = visibility.is_null();
  }
  if (!result.cancelled) report(-1, 0);

  std::sort(frame_stats.begin(), frame_stats.end(),
            [](const json& a, const json& b) { return a.value("index", 0) < b.value("index", 0); });
  json st = {{"format", "smokevis-study-stats/1"},
             {"study", study.name},
             {"method", method},
             {"spp", study.spp},
             {"seed", study.seed},
             {"frames_total", prog.frames_total},
             {"frames_done", prog.frames_done},
             {"frames_rendered_this_run", rendered},
             {"cancelled", result.cancelled},
             {"wall_seconds", elapsed()},
             {"frame_seconds", json::array()},
             {"frames", frame_stats}};
  if (opt.attempts > 0) st["attempts"] = opt.attempts;
  for (const auto& fsx : frame_stats) st["frame_seconds"].push_back(fsx.value("seconds", 0.0));
  for (const char* k : {"records_created", "records_reused", "records_extended"})
    st[k] = totals.contains(k) ? totals[k] : json(0);
  if (temporal) {
    st["cache"] = "spatio-temporal";
    st["records_extended"] = temporal_summary.value("records_extended", 0);
    st["spatiotemporal"] = temporal_summary;
  }
  st["totals"] = totals;
  if (!visibility.is_null()) st["visibility"] = visibility;
  result.stats = st;
  if (study.outputs.stats && !result.cancelled)
    writeTextAtomically((fs::path(opt.out_dir) / "study_stats.json").string(), st.dump(2) + "\n");
  return result;
}

}  // namespace smokevis
