// Spatio-temporal cache benchmark (issue 8): on a smoke scene with >= 6 keyframes, the
// spatio-temporal ARIC (`aric` in a study: build pass over all instants, then render from records)
// against ARIC rebuilt at every frame (`aric-perframe`), both through the study-level entry points
// of cache/render_methods.h. The spatio-temporal cache runs with both lifetime searches
// (cache/temporal_record.h: grow from one step, shorten from K_max).
// Default scene: the smoke corridor (scenes/smoke-corridor) with its layer descending over
// `--keyframes` keyframes 0..120 s (interface 0.4 -> 1.4 m below the ceiling, linearly; written
// with core/smoke_layer.h into a temporary folder, as `smokevis smoke-keyframes` does);
// `--scene S` benchmarks another scene's own keyframes (e.g. scenes/fds-corridor/scene.json).
//  * Cost: total time and records for a walking observer's sequence of N frames, and mean luminance
//    relRMSE against converged path-traced reference frames at `--ref-frames` of them.
//  * Flicker: temporal instability with a STATIC observer (so every pixel is a static region): the
//    mean absolute frame-to-frame luminance change relative to the mean luminance, for both caches
//    and for the converged reference sequence (its own noise is printed next to it: the relRMSE of
//    two reference renders with different seeds of one frame).
//  * Adding one keyframe: a cache built over the first K-1 keyframes, the last keyframe appended
//    (the daemon's case) and the instants after it built, against building everything afresh.
// Usage: spatiotemporal_bench [--scene S | --keyframes K] [--frames N] [--size W] [--spp N]
//                             [--ref-spp N] [--ref-frames N] [--threads T] [--record-samples N]
//                             [--skip-flicker 1] [--skip-append 1] [--skip-shortened 1]
// (--skip-shortened: the walking sequence with the grown lifetimes only; its row repeats them)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "cache/render_methods.h"
#include "core/geometry.h"
#include "core/image_compare.h"
#include "core/media.h"
#include "core/scene_loader.h"
#include "core/smoke_layer.h"

using namespace smokevis;

namespace {
double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
// Process CPU time over all threads (s): on a shared machine the wall times of two methods run one
// after the other see different loads; their CPU times do not (much).
double cpuNow() { return double(std::clock()) / double(CLOCKS_PER_SEC); }

struct Sequence {
  std::vector<Image> frames;
  double seconds = 0, build_seconds = 0, cpu_seconds = 0;
  uint64_t records = 0, volume_records = 0;
};

// Luminance relRMSE normalised by the reference's energy, sqrt(sum (a - r)^2 / sum r^2)
// (core/image_compare.h; per-pixel relative errors are undefined on the black pixels of a
// smoke-filled view).
double relRmse(const Image& a, const Image& ref) { return luminanceRelRMSE(a, ref); }

double meanY(const Image& img) {
  double s = 0;
  for (const auto& p : img.pixels) s += photometric(p);
  return s / double(std::max<size_t>(img.pixels.size(), 1));
}

// Mean over pixels and consecutive frames of |Y_{k+1} - Y_k|, over the mean luminance.
double flicker(const std::vector<Image>& f) {
  double d = 0, m = 0;
  size_t n = 0;
  for (size_t k = 0; k + 1 < f.size(); ++k)
    for (size_t i = 0; i < f[k].pixels.size(); ++i) {
      d += std::fabs(photometric(f[k + 1].pixels[i]) - photometric(f[k].pixels[i]));
      ++n;
    }
  for (const auto& x : f) m += meanY(x);
  m /= double(std::max<size_t>(f.size(), 1));
  return n && m > 0 ? d / double(n) / m : 0;
}

RenderSettings settingsAt(int spp, uint64_t seed, int threads, double t) {
  RenderSettings rs;
  rs.spp = spp;
  rs.seed = seed;
  rs.threads = threads;
  rs.time = float(t);
  return rs;
}

Sequence spatioTemporal(const Scene& s, const RayTracer& rt, const std::vector<StudyInstant>& in, int spp,
                        int threads, CacheParams p, CacheState* state, bool grow = true) {
  p.grow_lifetimes = grow;
  Sequence q;
  const double t0 = now(), c0 = cpuNow();
  nlohmann::json summary;
  const auto b = buildSpatioTemporal(s, rt, in, settingsAt(spp, 1, threads, 0), p, state, {}, &summary);
  q.build_seconds = now() - t0;
  for (const auto& i : in) {
    const MethodResult r = renderSpatioTemporal(s, rt, i, settingsAt(spp, 1, threads, i.time), p, state);
    q.frames.push_back(r.image);
  }
  q.seconds = now() - t0;
  q.cpu_seconds = cpuNow() - c0;
  uint64_t surf = 0, vol = 0, evals = 0, vevals = 0, carried = 0, cut_v = 0, cut_p = 0, discarded = 0;
  for (const auto& x : b) {
    q.records += x.value("records_created", 0);
    surf += x.value("surface_records_created", 0);
    vol += x.value("volume_records_created", 0);
    evals += x.value("evaluations", 0);
    vevals += x.value("value_evaluations", 0);
    carried += x.value("carried_primaries", 0);
    cut_v += x.value("lifetime_steps_cut_visibility", 0);
    cut_p += x.value("lifetime_steps_cut_photometry", 0);
    discarded += x.value("volume_records_discarded", 0);
  }
  std::printf("  (spatio-temporal, lifetimes %s: %llu surface + %llu volume records, %.2f full + %.2f value-only "
              "evaluations and %.2f carried primaries per record, "
              "lifetime steps cut per record: %.2f by visibility, %.2f by photometry; %llu volume evaluations of the "
              "fills discarded)\n",
              grow ? "grown" : "shortened", (unsigned long long)surf, (unsigned long long)vol,
              double(evals) / double(std::max<uint64_t>(1, surf + vol)),
              double(vevals) / double(std::max<uint64_t>(1, surf + vol)),
              double(carried) / double(std::max<uint64_t>(1, surf + vol)), double(cut_v) / double(std::max<uint64_t>(1, surf + vol)),
              double(cut_p) / double(std::max<uint64_t>(1, surf + vol)), (unsigned long long)discarded);
  return q;
}

Sequence perFrame(const Scene& s, const RayTracer& rt, const std::vector<StudyInstant>& in, int spp, int threads,
                  const CacheParams& p) {
  Sequence q;
  uint64_t discarded = 0;
  const double t0 = now(), c0 = cpuNow();
  for (const auto& i : in) {
    auto state = makeCacheState();
    const MethodResult r = renderWithMethod("aric", s, rt, i.camera, settingsAt(spp, 1, threads, i.time), p, state.get());
    q.frames.push_back(r.image);
    q.records += r.stats.value("records_created", 0);
    q.volume_records += r.stats.value("volume_records_created", 0);
    discarded += r.stats.value("volume_records_discarded", 0);
  }
  std::printf("  (per-frame: %llu records, of which %llu volume; %llu volume evaluations of the fills discarded)\n",
              (unsigned long long)q.records, (unsigned long long)q.volume_records, (unsigned long long)discarded);
  q.seconds = now() - t0;
  q.cpu_seconds = cpuNow() - c0;
  return q;
}

Image reference(const Scene& s, const RayTracer& rt, const StudyInstant& i, int spp, uint64_t seed, int threads) {
  return renderWithMethod("pt", s, rt, i.camera, settingsAt(spp, seed, threads, i.time), CacheParams{}).image;
}
// The smoke corridor with its layer descending over k keyframes (see the header); returns the
// scene file written into dir.
std::string corridorWithKeyframes(int k, const std::string& dir) {
  const std::string src = std::string(SMOKEVIS_SOURCE_DIR) + "/scenes/smoke-corridor";
  std::filesystem::create_directories(dir);
  std::vector<float> times, depths;
  for (int i = 0; i < k; ++i) {
    const float u = k > 1 ? float(i) / float(k - 1) : 0.0f;
    times.push_back(120.0f * u);
    depths.push_back(0.4f + 1.0f * u);
  }
  SmokeLayerParams lp;  // the bundled scene's parameters (scenes/smoke-corridor/README.md)
  lp.sigma_layer = 0.5f;
  const auto files = writeSmokeKeyframes(lp, times, depths, dir);
  std::ifstream in(src + "/scene.json");
  nlohmann::json j = nlohmann::json::parse(in);
  auto& ks = j["media"][0]["keyframes"];
  ks = nlohmann::json::array();
  for (const auto& f : files) ks.push_back({{"time", f.time}, {"vdb", f.path}, {"grid", "extinction"}});
  const std::string out = dir + "/scene.json";
  std::ofstream(out) << j.dump(1);
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress visible when redirected to a file
  std::string scene_path;
  int frames = 48, width = 64, spp = 2, ref_spp = 256, ref_frames = 6, threads = 0, record_samples = 128;
  int keyframes = 7;
  bool skip_flicker = false, skip_append = false, skip_shortened = false;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--scene")) scene_path = argv[i + 1];
    else if (!std::strcmp(argv[i], "--keyframes")) keyframes = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--skip-flicker")) skip_flicker = std::atoi(argv[i + 1]) != 0;
    else if (!std::strcmp(argv[i], "--skip-append")) skip_append = std::atoi(argv[i + 1]) != 0;
    else if (!std::strcmp(argv[i], "--skip-shortened")) skip_shortened = std::atoi(argv[i + 1]) != 0;
    else if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--size")) width = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--spp")) spp = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--ref-spp")) ref_spp = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--ref-frames")) ref_frames = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--record-samples")) record_samples = std::atoi(argv[i + 1]);
  }
  // The generated scene's folder is this process's own (two benches at once used to overwrite each
  // other's keyframes mid-run), removed at exit.
  struct TempDir {
    std::filesystem::path path;
    ~TempDir() {
      std::error_code ec;
      if (!path.empty()) std::filesystem::remove_all(path, ec);
    }
  } generated;
  if (scene_path.empty()) {
    generated.path = std::filesystem::temp_directory_path() /
                     ("smokevis_st_bench_" + std::to_string(keyframes) + "_" + std::to_string(::getpid()));
    scene_path = corridorWithKeyframes(keyframes, generated.path.string());
  }
  Scene s = loadScene(scene_path);
  s.camera.height = std::max(1, width * s.camera.height / std::max(1, s.camera.width));
  s.camera.width = width;
  RayTracer rt(s);
  std::vector<double> keys;
  for (const auto& m : s.media)
    for (const auto& k : m->keyframes()) keys.push_back(k.time);
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  if (keys.size() < 2) {
    std::fprintf(stderr, "%s: the smoke has %zu keyframe(s); the benchmark needs >= 2\n", scene_path.c_str(), keys.size());
    return 2;
  }
  CacheParams p;
  p.record_samples = record_samples;
  const double t_a = keys.front(), t_b = keys.back();
  // Walking observer: from the scene camera, 60% of the way to its look-at point over the sequence.
  std::vector<StudyInstant> walk, still;
  for (int k = 0; k < frames; ++k) {
    const double u = frames > 1 ? double(k) / double(frames - 1) : 0.0;
    StudyInstant in;
    in.time = t_a + u * (t_b - t_a);
    in.camera = s.camera;
    still.push_back(in);
    const Vec3 step = (s.camera.look_at - s.camera.position) * float(0.6 * u);
    in.camera.position = s.camera.position + step;
    in.camera.look_at = s.camera.look_at + step;
    walk.push_back(in);
  }
  std::printf("# %s: %dx%d, %zu keyframes (t = %.2f..%.2f s), %d frames, %d spp, record_samples %d, ref %d spp\n",
              scene_path.c_str(), s.camera.width, s.camera.height, keys.size(), t_a, t_b, frames, spp, record_samples,
              ref_spp);

  // Cost on the walking sequence.
  auto st_state = makeCacheState(), sh_state = makeCacheState();
  const Sequence w_st = spatioTemporal(s, rt, walk, spp, threads, p, st_state.get(), true);
  const Sequence w_sh = skip_shortened ? w_st : spatioTemporal(s, rt, walk, spp, threads, p, sh_state.get(), false);
  const Sequence w_pf = perFrame(s, rt, walk, spp, threads, p);
  double err_st = 0, err_sh = 0, err_pf = 0;
  const int nref = std::max(1, std::min(ref_frames, frames));
  double ref_seconds = 0;
  for (int j = 0; j < nref; ++j) {
    const int k = nref > 1 ? j * (frames - 1) / (nref - 1) : 0;
    const double t0 = now();
    const Image ref = reference(s, rt, walk[size_t(k)], ref_spp, 1000 + uint64_t(k), threads);
    ref_seconds += now() - t0;
    err_st += relRmse(w_st.frames[size_t(k)], ref) / nref;
    err_sh += relRmse(w_sh.frames[size_t(k)], ref) / nref;
    err_pf += relRmse(w_pf.frames[size_t(k)], ref) / nref;
  }
  std::printf("\n## cost, walking observer\n| method | total time (s) | of which build (s) | CPU time (s) | records created | "
              "mean relRMSE vs ref (%d frames) |\n|---|---|---|---|---|---|\n", nref);
  std::printf("| aric (spatio-temporal, lifetimes grown) | %.2f | %.2f | %.2f | %llu | %.4f |\n", w_st.seconds,
              w_st.build_seconds, w_st.cpu_seconds, (unsigned long long)w_st.records, err_st);
  std::printf("| aric (spatio-temporal, lifetimes shortened) | %.2f | %.2f | %.2f | %llu | %.4f |\n", w_sh.seconds,
              w_sh.build_seconds, w_sh.cpu_seconds, (unsigned long long)w_sh.records, err_sh);
  std::printf("| aric-perframe | %.2f | | %.2f | %llu | %.4f |\n", w_pf.seconds, w_pf.cpu_seconds,
              (unsigned long long)w_pf.records, err_pf);
  std::printf("speed-up over per-frame (same run): grown %.2fx, shortened %.2fx (CPU time: %.2fx, %.2fx); "
              "reference frames: %.1f s each\n",
              w_pf.seconds / w_st.seconds, w_pf.seconds / w_sh.seconds, w_pf.cpu_seconds / w_st.cpu_seconds,
              w_pf.cpu_seconds / w_sh.cpu_seconds, ref_seconds / nref);
  std::fflush(stdout);
  if (skip_flicker && skip_append) return 0;

  // Flicker on a static observer.
  auto still_state = makeCacheState();
  Sequence f_st;
  if (!skip_flicker) {
  f_st = spatioTemporal(s, rt, still, spp, threads, p, still_state.get());
  const Sequence f_pf = perFrame(s, rt, still, spp, threads, p);
  std::vector<Image> ref_seq;
  for (const auto& in : still) ref_seq.push_back(reference(s, rt, in, ref_spp, 7, threads));
  const Image ref_other = reference(s, rt, still[0], ref_spp, 8, threads);
  std::printf("\n## flicker, static observer (mean |dY| between consecutive frames / mean Y)\n"
              "| sequence | flicker | ratio to reference |\n|---|---|---|\n");
  const double fr = flicker(ref_seq);
  std::printf("| pt reference, %d spp (one seed for all frames) | %.4f | 1 |\n", ref_spp, fr);
  std::printf("| aric (spatio-temporal) | %.4f | %.2f |\n", flicker(f_st.frames), flicker(f_st.frames) / fr);
  std::printf("| aric-perframe | %.4f | %.2f |\n", flicker(f_pf.frames), flicker(f_pf.frames) / fr);
  std::printf("reference noise: relRMSE of two %d-spp renders of frame 0 with different seeds: %.4f\n", ref_spp,
              relRmse(ref_other, ref_seq[0]));
  std::printf("static sequence cost: spatio-temporal %.2f s (%llu records), per-frame %.2f s (%llu records)\n",
              f_st.seconds, (unsigned long long)f_st.records, f_pf.seconds, (unsigned long long)f_pf.records);
  std::fflush(stdout);
  }

  // Adding one keyframe to a built cache vs rebuilding: the scene without its last keyframe, the
  // instants up to the previous keyframe built, then the keyframe appended (as the daemon's
  // AddKeyframe does) and the instants after it built; against one fresh build of all instants.
  if (!skip_append) {
    if (skip_flicker) f_st = spatioTemporal(s, rt, still, spp, threads, p, still_state.get());
    const double t_last = keys.back(), t_prev = keys[keys.size() - 2];
    std::ifstream in(scene_path);
    nlohmann::json j = nlohmann::json::parse(in);
    const std::string base = std::filesystem::path(scene_path).parent_path().string();
    std::vector<std::pair<std::string, nlohmann::json>> dropped;  // medium name, keyframe
    for (auto& m : j["media"]) {
      if (!m.contains("keyframes")) continue;
      auto& ks = m["keyframes"];
      for (size_t k = 0; k < ks.size(); ++k)
        if (std::fabs(ks[k]["time"].get<double>() - t_last) < 1e-6) {
          dropped.push_back({m.value("name", ""), ks[k]});
          ks.erase(k);
          break;
        }
    }
    Scene s2 = loadSceneFromString(j.dump(), base, scene_path);
    s2.camera = s.camera;
    RayTracer rt2(s2);
    std::vector<StudyInstant> before, after;
    for (const auto& x : still) (x.time <= t_prev + 1e-9 ? before : after).push_back(x);
    auto inc = makeCacheState();
    nlohmann::json summary;
    buildSpatioTemporal(s2, rt2, before, settingsAt(spp, 1, threads, 0), p, inc.get(), {}, &summary);
    for (const auto& [name, k] : dropped)
      for (auto& m : s2.media)
        if (m->name() == name)
          m->addKeyframe(Medium::readKeyframe((std::filesystem::path(base) / k["vdb"].get<std::string>()).string(),
                                              k.value("grid", "extinction"), k["time"].get<float>()));
    const double t0 = now();
    const auto b_inc = buildSpatioTemporal(s2, rt2, after, settingsAt(spp, 1, threads, 0), p, inc.get(), {}, &summary);
    const double inc_s = now() - t0;
    uint64_t inc_created = 0, inc_reused = 0;
    for (const auto& x : b_inc) inc_created += x.value("records_created", 0), inc_reused += x.value("records_reused", 0);
    std::printf("\n## adding one keyframe (t = %.2f after %.2f; %zu instants after it)\n", t_last, t_prev, after.size());
    std::printf("| | build time (s) | records |\n|---|---|---|\n");
    std::printf("| append keyframe + build the new instants | %.2f | %llu extended, %llu created, %llu reuses |\n",
                inc_s, (unsigned long long)summary.value("records_extended", 0), (unsigned long long)inc_created,
                (unsigned long long)inc_reused);
    std::printf("| fresh build of all %zu instants (the static sequence's build above) | %.2f | %llu |\n",
                still.size(), f_st.build_seconds, (unsigned long long)f_st.records);
  }
  return 0;
}
