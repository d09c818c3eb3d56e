// Run time against error for pt, ARIC, MDIC, HMDIC (issue 4): on the Cornell box, on a room
// where a spot lights a wall behind a box (hard shadows + a strong secondary source) and on an
// office with 12 ceiling panels and ~45 000 triangles (officeScene), each method at 5 quality
// settings against a converged pt reference. Writes a CSV and a time-vs-error PNG plot.
// Also reported: the error away from emitters (pixels > 2 px from any pixel centre that sees one),
// since a visible light panel dominates the whole-image luminance relRMSE with its edge pixels'
// camera-sample noise (docs/method.md). Caches render at --cache-spp camera samples per pixel.
// Scene "haze" (issue 7 "Baseline"): a closed black room in a homogeneous medium, sigma_s = sigma_a
// = 0.225 1/m (the seed's record-count comparison), ARIC with adaptive vs spherical volume zones
// (sphere-min, sphere-harmonic) at chi 0.15 / 0.05 / 0.01, and the volume records each zone kind
// needs at the adaptive zones' error (log-log interpolation along its Pareto frontier). Scene
// "corridor": the same zone sweep on scenes/smoke-corridor (the scene's view); "corridor2": the same
// scene from a second camera, mid-corridor at eye height looking up at the hanging exit sign
// (corridor2View). On the corridor scenes the pt rows are chosen after the ARIC rows so that their
// wall times bracket the ARIC rows' (ptSppBracket), and each ARIC row gets pt's relRMSE at the same
// wall time (log-log along the pt rows; "extrapolated" outside their range) and the ratio ARIC / pt
// (issue 7's target: <= 1/3), whole image and away from emitters.
//   cache_vs_error [--size N] [--ref-spp N] [--cache-spp N[,N...]] [--threads T] [--out DIR]
//                  [--scenes cornell,spot,office,haze,corridor,corridor2] [--chis 0.15,0.05,0.01]
//                  [--sphere-a 0.2,0.5,1] [--rhos 0.1] [--rmax R] [--methods pt,aric,mdic,hmdic] [--time T]
//                  [--ward-direct 64,256] [--ward-a 0.6,0.4,0.25,0.15,0.1] [--record-samples N] [--pt-spps 4,16,64]
//                  [--render-repeats N] [--seeds 11[,S...]] [--zones adaptive,sphere-min,sphere-harmonic]
// (zone sweep: the adaptive zones at every rho x chi, the spheres at every a x chi, a = Ward's
// accuracy, radius a R; "records at equal error" is read along each kind's Pareto frontier;
// --rmax: the zones' clamp in metres for the sweep, CacheParams::rmax, default from the scene's size;
// --methods: which of the cornell / spot / office rows to run, e.g. "pt,aric" for large images, where
// HMDIC's fill at a = 0.1 takes many minutes; --pt-spps: their pt rows' samples per pixel (default
// 4,16,64,256,1024; fewer for large images); --time: the smoke's simulation time in seconds for
// every render, RenderSettings::time, default 0 (scenes/smoke-corridor: keyframes at 0 / 60 / 120 s,
// blended between); T != 0 is in the references' file names (..._t120.exr) and in the CSV's last
// column, time_s; --ward-direct: extra MDIC / HMDIC rows at a = 0.25 with these light samples per
// pixel at render (the methods' default: 16); --ward-a: the a values of the MDIC / HMDIC rows
// (default 0.6,0.4,0.25,0.15,0.1); --record-samples: hemisphere samples per record of
// every cache row, CacheParams::record_samples, default 256; --render-repeats: each cache row
// renders N times from its records and reports the median render time (renders of ~0.1 s are too
// short to time once); --cache-spp: the caches' render samples per pixel, default 16; a list (e.g.
// 1,2,4) runs the zone sweep's rows at each (settings "... spp=N"), the other scenes' rows at the
// first; --seeds: the zone sweep's cache rows render with each of these seeds (default 11; settings
// "... seed=S"), and on the corridors each setting's equal-time ratios are summarised over them
// (median, range, how many <= 1/3; the pt rows stay at seed 11). The reference is also written as
// a PNG preview, OUT/ref_<scene>.png; --zones: which zone kinds the sweep runs, default all three.)
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <tbb/task_arena.h>

#include "bench/bench_scenes.h"
#include "bench/bench_stats.h"
#include "cache/cache_common.h"
#include "cache/cache_state.h"
#include "cache/render_methods.h"
#include "cache/ward_cache.h"
#include "core/image_compare.h"
#include "core/film.h"
#include "core/geometry.h"
#include "core/media.h"
#include "core/scene_loader.h"

using namespace smokevis;
using namespace smokevis::bench;

namespace {
// Luminance relRMSE, sqrt(sum (a - r)^2 / sum r^2) (core/image_compare.h).
double relRmse(const Image& a, const Image& ref) { return luminanceRelRMSE(a, ref); }

struct Row {
  std::string scene, method, setting;  // method: the series (aric volume zones: "aric-sphere-min", ...)
  double records = 0, fill = 0, render = 0, total = 0, err = 0, err_ne = 0;
  double volume_records = 0, memory = 0, volume_record_bytes = 0, chi = 0;
  double knob = 0;  // volume-zone sweep: rho of the adaptive zones, a of the spheres
  std::string group;  // zone sweep with several --seeds: the setting without its seed
  uint64_t seed = 11;  // the cache rows' render seed
  // Corridor scenes, ARIC rows: pt's relRMSE at this row's total time (whole image, away from
  // emitters), how it was read ("interpolated" / "extrapolated"; empty: not computed).
  double pt_err = 0, pt_err_ne = 0;
  std::string equal_time;
  // The same with the reference's own noise taken out of every error first (lessNoise): pt's at
  // equal time interpolated along the pt rows' noise-free errors (rows within the noise left out).
  double pt_err_less_noise = 0, pt_err_ne_less_noise = 0;
};

// The corridor's second view: mid-corridor at eye height (1, 1.7, 6) m, looking at the centre of
// the hanging exit sign (1, 2.05, 10) m, 4 m ahead, past the second luminaire and under the smoke
// layer; the scene's 55 degree field of view and aspect ratio.
void corridor2View(Scene& s) {
  s.camera.position = {1.0f, 1.7f, 6.0f};
  s.camera.look_at = {1.0f, 2.05f, 10.0f};
  s.camera.up = {0, 1, 0};
}

// pt's relRMSE at wall time t along the pt rows `pts` (log-log, between the two rows whose times
// bracket t; outside their range along the line through the two nearest rows, *how =
// "extrapolated"). Needs two rows with distinct times; NaN otherwise.
double ptErrorAtTime(std::vector<const Row*> pts, double t, bool away, std::string* how) {
  std::sort(pts.begin(), pts.end(), [](const Row* a, const Row* b) { return a->total < b->total; });
  pts.erase(std::remove_if(pts.begin(), pts.end(), [&](const Row* r) { return !(r->total > 0) || !((away ? r->err_ne : r->err) > 0); }),
            pts.end());
  *how = "";
  if (pts.size() < 2 || !(t > 0) || pts.front()->total == pts.back()->total) return std::nan("");
  size_t i = 0;
  while (i + 2 < pts.size() && pts[i + 1]->total < t) ++i;
  const Row *a = pts[i], *b = pts[i + 1];
  *how = t >= pts.front()->total && t <= pts.back()->total ? "interpolated" : "extrapolated";
  const double ea = away ? a->err_ne : a->err, eb = away ? b->err_ne : b->err;
  if (a->total == b->total) return std::sqrt(ea * eb);
  const double u = (std::log(t) - std::log(a->total)) / (std::log(b->total) - std::log(a->total));
  return std::exp(std::log(ea) + u * (std::log(eb) - std::log(ea)));
}

// An error against a reference with its own noise n (independent of the image's error), less that
// noise in quadrature: sqrt(e^2 - n^2); NaN when e is within the noise.
double lessNoise(double e, double n) { return e > n ? std::sqrt(e * e - n * n) : std::nan(""); }

// pt sample counts whose wall times bracket [tmin, tmax], from a measured pt time per sample
// `sec_per_spp`: the smallest multiple of 64 expected at >= 1.1 tmax, then down by factors of 4
// (multiples of 16, at least 16 spp) to the first one expected at <= tmin / 1.1, ascending.
std::vector<int> ptSppBracket(double sec_per_spp, double tmin, double tmax) {
  const int hi = 64 * int(std::min(std::ceil(1.1 * tmax / sec_per_spp / 64), double(1 << 16)));
  std::vector<int> v{std::max(hi, 64)};
  while (v.back() / 4 >= 16 && v.back() * sec_per_spp > tmin / 1.1) v.push_back(std::max(16, v.back() / 4 / 16 * 16));
  std::reverse(v.begin(), v.end());
  return v;
}

// Log-log scatter plot: x = Row::*x (total seconds, or volume records), y = relRMSE; one colour per
// series, points joined.
void plot(const std::vector<Row>& rows_in, const std::string& scene, const std::string& path, bool away,
          double Row::*xof = &Row::total) {
  std::vector<Row> rows = rows_in;
  for (Row& r : rows) {
    if (away) r.err = r.err_ne;
    r.total = r.*xof;
  }
  const int W = 640, H = 480, m = 50;
  std::vector<unsigned char> rgb(size_t(W) * H * 3, 255);
  double xmin = 1e30, xmax = 0, ymin = 1e30, ymax = 0;
  for (const Row& r : rows)
    if (r.scene == scene && r.total > 0 && r.err > 0) {
      xmin = std::min(xmin, r.total), xmax = std::max(xmax, r.total);
      ymin = std::min(ymin, r.err), ymax = std::max(ymax, r.err);
    }
  if (!(xmax > 0)) return;
  xmin = std::pow(10, std::floor(std::log10(xmin))), xmax = std::pow(10, std::ceil(std::log10(xmax)));
  ymin = std::pow(10, std::floor(std::log10(ymin))), ymax = std::pow(10, std::ceil(std::log10(ymax)));
  auto X = [&](double v) { return m + (W - 2 * m) * (std::log10(v) - std::log10(xmin)) / (std::log10(xmax) - std::log10(xmin)); };
  auto Y = [&](double v) { return H - m - (H - 2 * m) * (std::log10(v) - std::log10(ymin)) / (std::log10(ymax) - std::log10(ymin)); };
  auto put = [&](int x, int y, const unsigned char* c) {
    if (x < 0 || y < 0 || x >= W || y >= H) return;
    for (int i = 0; i < 3; ++i) rgb[3 * (size_t(y) * W + x) + i] = c[i];
  };
  auto line = [&](double x0, double y0, double x1, double y1, const unsigned char* c) {
    const int n = int(std::max(std::fabs(x1 - x0), std::fabs(y1 - y0))) + 1;
    for (int i = 0; i <= n; ++i) put(int(x0 + (x1 - x0) * i / n), int(y0 + (y1 - y0) * i / n), c);
  };
  const unsigned char black[3] = {0, 0, 0}, grey[3] = {210, 210, 210};
  for (double d = xmin; d <= xmax * 1.001; d *= 10) line(X(d), m, X(d), H - m, grey);
  for (double d = ymin; d <= ymax * 1.001; d *= 10) line(m, Y(d), W - m, Y(d), grey);
  line(m, H - m, W - m, H - m, black);
  line(m, m, m, H - m, black);
  const std::map<std::string, std::array<unsigned char, 3>> col = {
      {"pt", {0, 0, 0}},           {"aric", {220, 30, 30}},           {"mdic", {30, 90, 220}},
      {"hmdic", {30, 170, 60}},    {"aric-sphere-min", {30, 90, 220}}, {"aric-sphere-harmonic", {30, 170, 60}}};
  for (const auto& [meth, c] : col) {
    double px = -1, py = -1;
    for (const Row& r : rows) {
      if (r.scene != scene || r.method != meth || !(r.err > 0) || !(r.total > 0)) continue;
      const double x = X(r.total), y = Y(r.err);
      for (int dy = -3; dy <= 3; ++dy)
        for (int dx = -3; dx <= 3; ++dx) put(int(x) + dx, int(y) + dy, c.data());
      if (px >= 0) line(px, py, x, y, c.data());
      px = x, py = y;
    }
  }
  writePngRgb8(rgb, W, H, path);
}

// Fewest volume records with which the points `pts` (one family: a zone kind over its settings)
// reach relRMSE e: along their Pareto frontier (sorted by records, each point kept if its error is
// below that of every point with fewer records), log-log interpolated between the two frontier
// points around e. If the first frontier point is already below e its count is returned with
// *bound = true (an upper bound); NaN if no point reaches e.
double recordsAtError(std::vector<const Row*> pts, double e, bool* bound) {
  *bound = false;
  std::sort(pts.begin(), pts.end(), [](const Row* a, const Row* b) {
    return a->volume_records < b->volume_records || (a->volume_records == b->volume_records && a->err < b->err);
  });
  std::vector<const Row*> f;
  for (const Row* r : pts)
    if (r->err > 0 && r->volume_records > 0 && (f.empty() || r->err < f.back()->err)) f.push_back(r);
  if (f.empty() || e < f.back()->err) return std::nan("");
  if (e >= f.front()->err) {
    *bound = e > f.front()->err;
    return f.front()->volume_records;
  }
  for (size_t i = 0; i + 1 < f.size(); ++i)
    if (e <= f[i]->err && e >= f[i + 1]->err) {
      const double t = (std::log(e) - std::log(f[i]->err)) / (std::log(f[i + 1]->err) - std::log(f[i]->err));
      return std::exp(std::log(f[i]->volume_records) +
                      t * (std::log(f[i + 1]->volume_records) - std::log(f[i]->volume_records)));
    }
  return std::nan("");
}
}  // namespace

int main(int argc, char** argv) {
  int size = 96, ref_spp = 1024, threads = 0;
  std::string cache_spp_list = "16";  // the caches' render spp; the zone sweeps run each of a list
  std::string out = ".", scenes = "cornell,spot", chis = "0.15,0.05,0.01", sphere_as = "0.2,0.5,1", rhos = "0.1";
  std::string methods = "pt,aric,mdic,hmdic";  // cornell / spot / office rows
  std::string pt_spps = "4,16,64,256,1024";     // their pt rows
  std::string ward_direct;                      // extra MDIC / HMDIC rows at these light samples per pixel
  std::string ward_as = "0.6,0.4,0.25,0.15,0.1";  // Ward's accuracy a of the MDIC / HMDIC rows
  double zone_rmax = -1;  // < 0: from the scene size
  float time = 0;         // the smoke's simulation time (s)
  int record_samples = CacheParams{}.record_samples;
  int render_repeats = 1;  // cache rows: median render time of this many renders from the same records
  std::string seed_list = "11";  // the zone sweep's cache rows, one row per seed
  std::string zone_list = "adaptive,sphere-min,sphere-harmonic";  // the zone sweep's kinds
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--size")) size = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--ref-spp")) ref_spp = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--cache-spp")) cache_spp_list = argv[i + 1];
    if (!std::strcmp(argv[i], "--out")) out = argv[i + 1];
    if (!std::strcmp(argv[i], "--scenes")) scenes = argv[i + 1];
    if (!std::strcmp(argv[i], "--chis")) chis = argv[i + 1];
    if (!std::strcmp(argv[i], "--sphere-a")) sphere_as = argv[i + 1];
    if (!std::strcmp(argv[i], "--rhos")) rhos = argv[i + 1];
    if (!std::strcmp(argv[i], "--rmax")) zone_rmax = std::atof(argv[i + 1]);
    if (!std::strcmp(argv[i], "--methods")) methods = argv[i + 1];
    if (!std::strcmp(argv[i], "--pt-spps")) pt_spps = argv[i + 1];
    if (!std::strcmp(argv[i], "--time")) time = float(std::atof(argv[i + 1]));
    if (!std::strcmp(argv[i], "--ward-direct")) ward_direct = argv[i + 1];
    if (!std::strcmp(argv[i], "--ward-a")) ward_as = argv[i + 1];
    if (!std::strcmp(argv[i], "--render-repeats")) render_repeats = std::max(1, std::atoi(argv[i + 1]));
    if (!std::strcmp(argv[i], "--record-samples")) record_samples = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--seeds")) seed_list = argv[i + 1];
    if (!std::strcmp(argv[i], "--zones")) zone_list = argv[i + 1];
  }
  std::filesystem::create_directories(out);  // the references, CSV and plots go there
  auto words = [](const std::string& list) {  // "a,b,c" -> {"a", "b", "c"}
    std::vector<std::string> v;
    for (size_t at = 0; at < list.size();) {
      const size_t end = std::min(list.find(',', at), list.size());
      v.push_back(list.substr(at, end - at));
      at = end + 1;
    }
    return v;
  };
  auto numbers = [&](const std::string& list) {
    std::vector<double> v;
    for (const std::string& w : words(list)) v.push_back(std::atof(w.c_str()));
    return v;
  };
  std::vector<int> cache_spps;
  for (double v : numbers(cache_spp_list)) cache_spps.push_back(std::max(1, int(v)));
  const int cache_spp = cache_spps.at(0);  // the cornell / spot / office rows
  std::vector<uint64_t> seeds;
  for (double v : numbers(seed_list)) seeds.push_back(uint64_t(std::max(0.0, v)));
  if (seeds.empty()) seeds.push_back(11);
  std::vector<VolumeZone> zone_kinds;
  for (const std::string& w : words(zone_list)) {
    const std::optional<VolumeZone> z = parseVolumeZone(w);
    if (!z) {
      std::fprintf(stderr, "cache_vs_error: --zones: unknown zone kind '%s' (expected %s)\n", w.c_str(),
                   kVolumeZoneNames);
      return 2;
    }
    zone_kinds.push_back(*z);
  }
  const std::vector<double> chi_values = numbers(chis), a_values = numbers(sphere_as), rho_values = numbers(rhos);
  const std::vector<std::string> scene_list = words(scenes), method_list = words(methods);
  std::vector<Row> rows;
  std::ofstream csv(out + "/cache_vs_error.csv");
  csv << "scene,method,setting,records,fill_s,render_s,total_s,lum_relrmse,lum_relrmse_away_from_emitters,"
         "volume_records,cache_memory_bytes,bytes_per_volume_record,pt_relrmse_equal_time,"
         "pt_relrmse_away_equal_time,aric_over_pt,aric_over_pt_away,equal_time,ref_noise,ref_noise_away,"
         "pt_less_noise_equal_time,pt_away_less_noise_equal_time,aric_over_pt_less_noise,"
         "aric_over_pt_away_less_noise,time_s\n";
  for (const std::string name : {"cornell", "spot", "office", "haze", "corridor", "corridor2"}) {
    if (std::find(scene_list.begin(), scene_list.end(), name) == scene_list.end()) continue;
    const bool corridor = name == "corridor" || name == "corridor2";
    const bool zones = name == "haze" || corridor;  // the volume-zone sweep
    Scene scene = name == "spot"     ? spotScene(size)
                  : name == "office" ? officeScene(size)
                  : name == "haze"   ? hazeScene(size)
                                   : loadScene(std::string(SMOKEVIS_SOURCE_DIR) +
                                               (name == "cornell" ? "/scenes/cornell-box/scene.json"
                                                                  : "/scenes/smoke-corridor/scene.json"));
    if (name == "cornell") scene.camera.width = scene.camera.height = size;
    if (name == "corridor2") corridor2View(scene);
    if (corridor) {  // keep the view's aspect ratio
      scene.camera.height = std::max(1, int(std::lround(double(size) * scene.camera.height / scene.camera.width)));
      scene.camera.width = size;
    }
    RayTracer tracer(scene);
    const std::vector<uint8_t> near = pixelsNearEmitters(tracer, scene.camera);
    RenderSettings rs;
    rs.threads = threads;
    rs.seed = 11;
    rs.spp = ref_spp;
    rs.time = time;
    char time_tag[32] = "";  // "_t120" (T != 0): references of different times are never mixed
    if (time != 0) std::snprintf(time_tag, sizeof time_tag, "_t%g", double(time));
    // A pt reference at ref_spp with `seed`, read from OUT/<prefix>_<scene>_<size>_<spp>[_t<T>].exr
    // if a run left one there, else rendered and written there.
    auto reference = [&](const std::string& prefix, uint64_t seed) {
      const std::string path = out + "/" + prefix + "_" + name + "_" + std::to_string(size) + "_" +
                               std::to_string(ref_spp) + time_tag + ".exr";
      {
        std::ifstream f(path);
        if (f.good()) return readSpectralExr(path);
      }
      RenderSettings r2 = rs;
      r2.seed = seed;
      Image img = renderWithMethod("pt", scene, tracer, scene.camera, r2, CacheParams{}).image;
      writeSpectralExr(img, path);
      return img;
    };
    const Image ref = reference("ref", 99);
    {
      const std::vector<float> y = luminanceOf(ref);
      double sum = 0;
      for (float v : y) sum += v;
      std::printf("%-8s smoke time %g s, reference %d spp mean luminance %.4f cd/m2\n", name.c_str(), double(time),
                  ref_spp, y.empty() ? 0.0 : sum / double(y.size()));
    }
    writePng(ref, out + "/ref_" + name + ".png", std::nanf(""));  // a preview of the view (auto exposure)
    double noise = 0, noise_ne = 0;  // one reference's own noise (zone sweeps)
    auto writeCsv = [&](const Row& row) {
      csv << name << ',' << row.method << ',' << row.setting << ',' << row.records << ',' << row.fill << ','
          << row.render << ',' << row.total << ',' << row.err << ',' << row.err_ne << ',' << row.volume_records << ','
          << row.memory << ',' << row.volume_record_bytes << ',';
      if (!row.equal_time.empty())
        csv << row.pt_err << ',' << row.pt_err_ne << ',' << row.err / row.pt_err << ',' << row.err_ne / row.pt_err_ne
            << ',' << row.equal_time;
      else
        csv << ",,,,";
      csv << ',';
      if (zones) csv << noise << ',' << noise_ne;
      else csv << ',';
      csv << ',';
      if (!row.equal_time.empty())
        csv << row.pt_err_less_noise << ',' << row.pt_err_ne_less_noise << ','
            << lessNoise(row.err, noise) / row.pt_err_less_noise << ','
            << lessNoise(row.err_ne, noise_ne) / row.pt_err_ne_less_noise;
      else
        csv << ",,,";
      csv << ',' << time << std::endl;
    };
    // A measured row: its errors against the reference, kept, written (corridor rows: after the
    // equal-time readout) and printed.
    auto keep = [&](Row row, const Image& img) {
      row.err = relRmse(img, ref);
      row.err_ne = luminanceRelRMSE(img, ref, near);
      rows.push_back(row);
      if (!corridor) writeCsv(row);
      std::printf(
          "%-8s %-20s %-16s records %6.0f volume %6.0f fill %7.2f s render %7.2f s total %7.2f s relRMSE %.4f (away "
          "from emitters %.4f) memory %.2f MB\n",
          name.c_str(), row.method.c_str(), row.setting.c_str(), row.records, row.volume_records, row.fill, row.render,
          row.total, row.err, row.err_ne, row.memory / 1e6);
      std::fflush(stdout);
    };
    auto run = [&](const std::string& m, const std::string& setting, int spp, CacheParams p,
                   const std::string& series = "", double knob = 0, uint64_t seed = 11,
                   const std::string& group = "") {
      RenderSettings r = rs;
      r.spp = spp;
      r.seed = seed;
      // --render-repeats: the cache rows render again from the records they hold (the repeats'
      // fills find every candidate covered) and report the median render time.
      auto state = makeCacheState();
      const MethodResult res = renderWithMethod(m, scene, tracer, scene.camera, r, p, state.get());
      const double first_render = res.stats.value("render_seconds", res.stats.value("wall_seconds", 0.0));
      std::vector<double> renders{first_render};
      for (int k = 1; m != "pt" && k < render_repeats; ++k)
        renders.push_back(
            renderWithMethod(m, scene, tracer, scene.camera, r, p, state.get()).stats.value("render_seconds", 0.0));
      Row row;
      row.scene = name;
      row.method = series.empty() ? m : series;
      row.setting = setting;
      row.records = res.stats.value("records", 0.0);
      row.volume_records = res.stats.value("volume_records", 0.0);
      row.memory = res.stats.value("cache_memory_bytes", 0.0);
      row.volume_record_bytes = res.stats.value("bytes_per_volume_record", 0.0);
      row.chi = p.chi;
      row.knob = knob;
      row.group = group;
      row.seed = seed;
      row.fill = res.stats.value("fill_seconds", 0.0);
      row.render = median(renders);
      row.total = res.stats.value("wall_seconds", 0.0) - first_render + row.render;
      keep(row, res.image);
    };
    // Corridor scenes: pt rows whose times bracket the ARIC rows' (a 64-spp pt row measures pt's
    // time per sample), then each ARIC row's pt relRMSE at equal wall time and the ratio ARIC / pt.
    auto equalTime = [&] {
      double tmin = 1e30, tmax = 0;
      for (const Row& r : rows)
        if (r.scene == name && r.method != "pt") tmin = std::min(tmin, r.total), tmax = std::max(tmax, r.total);
      run("pt", "spp=64", 64, CacheParams{});
      const double sec_per_spp = std::max(rows.back().total, 1e-6) / 64;
      std::vector<int> spps = ptSppBracket(sec_per_spp, tmin, tmax);
      for (int spp : spps)
        if (spp != 64) run("pt", "spp=" + std::to_string(spp), spp, CacheParams{});
      // Under a changing load the estimate can miss: extend by 1.5x until the pt rows reach tmax (at most 3).
      for (int extra = 0; extra < 3 && rows.back().total < tmax; ++extra) {
        spps.push_back(int(spps.back() * 1.5) / 16 * 16);
        run("pt", "spp=" + std::to_string(spps.back()), spps.back(), CacheParams{});
      }
      std::vector<const Row*> pts;
      for (const Row& r : rows)
        if (r.scene == name && r.method == "pt") pts.push_back(&r);
      std::vector<Row> clean;  // the pt rows with the reference's noise taken out (NaN rows dropped by ptErrorAtTime)
      for (const Row* r : pts) {
        clean.push_back(*r);
        clean.back().err = lessNoise(r->err, noise);
        clean.back().err_ne = lessNoise(r->err_ne, noise_ne);
      }
      std::vector<const Row*> cpts;
      for (const Row& r : clean) cpts.push_back(&r);
      for (Row& r : rows) {
        if (r.scene != name || r.method == "pt") continue;
        std::string how, how_ne;
        r.pt_err = ptErrorAtTime(pts, r.total, false, &how);
        r.pt_err_ne = ptErrorAtTime(pts, r.total, true, &how_ne);
        r.equal_time = how;
        std::string chow, chow_ne;
        r.pt_err_less_noise = ptErrorAtTime(cpts, r.total, false, &chow);
        r.pt_err_ne_less_noise = ptErrorAtTime(cpts, r.total, true, &chow_ne);
        std::printf("%-9s equal time %7.2f s %-20s %-24s pt relRMSE %.4f (%s), ARIC/pt %.3f; away from emitters "
                    "pt %.4f, ARIC/pt %.3f (target <= 0.333); %.0f B per volume record, cache %.2f MB\n",
                    name.c_str(), r.total, r.method.c_str(), r.setting.c_str(), r.pt_err, how.c_str(),
                    r.err / r.pt_err, r.pt_err_ne, r.err_ne / r.pt_err_ne, r.volume_record_bytes, r.memory / 1e6);
        std::printf("%-9s            reference noise out: ARIC %.4f / pt %.4f (%s) = %.3f; away from emitters ARIC "
                    "%.4f / pt %.4f (%s) = %.3f\n",
                    name.c_str(), lessNoise(r.err, noise), r.pt_err_less_noise, chow.c_str(),
                    lessNoise(r.err, noise) / r.pt_err_less_noise, lessNoise(r.err_ne, noise_ne), r.pt_err_ne_less_noise,
                    chow_ne.c_str(), lessNoise(r.err_ne, noise_ne) / r.pt_err_ne_less_noise);
      }
      for (const Row& r : rows)
        if (r.scene == name) writeCsv(r);
      std::fflush(stdout);
    };
    if (zones) {
      // The reference's own noise: a second reference, another seed (reported; taken out only in
      // the corridor scenes' "less noise" readout).
      const Image ref2 = reference("ref2", 98);
      noise = relRmse(ref2, ref) / std::sqrt(2.0);
      noise_ne = luminanceRelRMSE(ref2, ref, near) / std::sqrt(2.0);
      std::printf("%-8s reference %d spp: two seeds differ by relRMSE %.4f (one reference's noise ~%.4f; away "
                  "from emitters %.4f, ~%.4f)\n",
                  name.c_str(), ref_spp, relRmse(ref2, ref), noise, luminanceRelRMSE(ref2, ref, near), noise_ne);
      if (!corridor)
        for (int spp : {64, 256, 1024}) run("pt", "spp=" + std::to_string(spp), spp, CacheParams{});
      // Adaptive zones over rho x chi (rho cuts their axes), spheres over a x chi (radius a R).
      for (VolumeZone z : zone_kinds)
        for (double knob : z == VolumeZone::Adaptive ? rho_values : a_values)
          for (double chi : chi_values)
            for (int spp : cache_spps)
              for (uint64_t seed : seeds) {
            CacheParams p;
            p.record_samples = record_samples;
            p.chi = chi;
            p.rmax = zone_rmax;
            (z == VolumeZone::Adaptive ? p.rho : p.a) = knob;
            p.volume_zone = z;
            const std::string series = z == VolumeZone::Adaptive ? "aric" : std::string("aric-") + volumeZoneName(z);
            const std::string setting =
                std::string(volumeZoneName(z)) + (z == VolumeZone::Adaptive ? " rho=" : " a=") +
                std::to_string(knob).substr(0, 4) + " chi=" + std::to_string(chi).substr(0, 5) +
                (cache_spps.size() > 1 ? " spp=" + std::to_string(spp) : std::string());
            run("aric", setting + (seeds.size() > 1 ? " seed=" + std::to_string(seed) : std::string()), spp, p, series,
                knob, seed, setting);
          }
      if (corridor) equalTime();
      // --seeds: each setting's equal-time ratios over the seeds (the pt rows are seed 11's).
      if (corridor && seeds.size() > 1) {
        std::vector<std::string> groups;
        for (const Row& r : rows)
          if (r.scene == name && !r.group.empty() && std::find(groups.begin(), groups.end(), r.group) == groups.end())
            groups.push_back(r.group);
        for (const std::string& g : groups) {
          std::vector<double> whole, away, err_ne;
          for (const Row& r : rows)
            if (r.scene == name && r.group == g) {
              whole.push_back(r.err / r.pt_err);
              away.push_back(r.err_ne / r.pt_err_ne);
              err_ne.push_back(r.err_ne);
            }
          const auto [amin, amax] = std::minmax_element(away.begin(), away.end());
          const auto [wmin, wmax] = std::minmax_element(whole.begin(), whole.end());
          const long under = std::count_if(away.begin(), away.end(), [](double v) { return v <= 1.0 / 3.0; });
          std::printf("%-9s over %zu seeds %-32s ARIC/pt whole median %.3f (%.3f-%.3f); away median %.3f (%.3f-%.3f), "
                      "%ld of %zu <= 0.333; away relRMSE median %.4f\n",
                      name.c_str(), away.size(), g.c_str(), median(whole), *wmin, *wmax, median(away), *amin, *amax,
                      under, away.size(), median(err_ne));
        }
      }
      // Records at equal error: for each adaptive point, the fewest records each spherical kind
      // needs for that relRMSE, over all its settings and at each a, and adaptive / sphere (issue 7's
      // target: <= 2/3 against sphere-harmonic). With several --seeds only the rows of the adaptive
      // row's own seed: the best of all seeds' spheres would be the luckiest noise draw.
      uint64_t same_seed = 0;
      auto family = [&](const std::string& m, double knob) {
        std::vector<const Row*> v;
        for (const Row& r : rows)
          if (r.scene == name && r.method == m && (std::isnan(knob) || r.knob == knob) &&
              (seeds.size() < 2 || r.seed == same_seed))
            v.push_back(&r);
        return v;
      };
      // --seeds: adaptive / sphere-harmonic (best of all a) per seed, for the summary below; where no
      // sphere reaches the adaptive error, the ratio is at most adaptive / the most sphere records.
      std::map<std::string, std::vector<std::pair<double, bool>>> seed_ratios;  // group -> (ratio, "<=")
      for (const Row& a : rows) {
        if (a.scene != name || a.method != "aric") continue;
        same_seed = a.seed;
        if (seeds.size() > 1) {
          bool bound = false;
          const auto fam = family("aric-sphere-harmonic", std::nan(""));
          const double n = recordsAtError(fam, a.err, &bound);
          double most = 0;
          for (const Row* r : fam) most = std::max(most, r->volume_records);
          if (std::isfinite(n)) seed_ratios[a.group].push_back({a.volume_records / n, false});
          else if (most > 0) seed_ratios[a.group].push_back({a.volume_records / most, true});
        }
        std::printf("%-8s equal error %.4f: adaptive %.0f volume records (%s)\n", name.c_str(), a.err, a.volume_records,
                    a.setting.c_str());
        for (const char* m : {"aric-sphere-min", "aric-sphere-harmonic"})
          for (double knob : [&] {
                 std::vector<double> k{std::nan("")};
                 k.insert(k.end(), a_values.begin(), a_values.end());
                 return k;
               }()) {
            bool bound = false;
            const double n = recordsAtError(family(m, knob), a.err, &bound);
            const std::string at = std::isnan(knob) ? "best of all a" : "a=" + std::to_string(knob).substr(0, 4);
            if (std::isfinite(n))
              std::printf("           %-16s %-13s %s%.0f records, adaptive/sphere %s%.3f\n", m + 5, at.c_str(),
                          bound ? "<= " : "", n, bound ? ">= " : "", a.volume_records / n);
            else
              std::printf("           %-16s %-13s does not reach it\n", m + 5, at.c_str());
          }
      }
      for (const auto& [g, v] : seed_ratios) {
        std::vector<double> r;
        std::string each;
        for (const auto& [ratio, at_most] : v) {
          r.push_back(ratio);
          each += (each.empty() ? "" : " ") + std::string(at_most ? "<=" : "") + std::to_string(ratio).substr(0, 4);
        }
        const long under = std::count_if(r.begin(), r.end(), [](double x) { return x <= 2.0 / 3.0; });
        std::printf("%-8s over %zu seeds %s: adaptive/sphere-harmonic records at equal error (same seed) %s; median "
                    "%.2f (an upper bound where '<=' entries count), %ld of %zu <= 0.667\n",
                    name.c_str(), r.size(), g.c_str(), each.c_str(), median(r), under, r.size());
      }
      plot(rows, name, out + "/cache_vs_error_" + name + ".png", false);
      plot(rows, name, out + "/cache_vs_error_" + name + "_records.png", false, &Row::volume_records);
      if (corridor) plot(rows, name, out + "/cache_vs_error_" + name + "_away_from_emitters.png", true);
      continue;
    }
    auto wanted = [&](const std::string& m) {
      return std::find(method_list.begin(), method_list.end(), m) != method_list.end();
    };
    if (wanted("pt"))
      for (double spp : numbers(pt_spps)) run("pt", "spp=" + std::to_string(int(spp)), int(spp), CacheParams{});
    for (double rho : {0.4, 0.2, 0.1, 0.05, 0.02}) {
      if (!wanted("aric")) break;
      CacheParams p;
      p.record_samples = record_samples;
      p.rho = rho;
      run("aric", "rho=" + std::to_string(rho).substr(0, 4), cache_spp, p);
    }
    for (const std::string m : {"mdic", "hmdic"})
      for (double a : numbers(ward_as)) {
        if (!wanted(m)) break;
        CacheParams p;
        p.record_samples = record_samples;
        p.a = a;
        run(m, "a=" + std::to_string(a).substr(0, 4), cache_spp, p);
      }
    // --ward-direct: MDIC / HMDIC at a = 0.25 with more light samples per pixel at render than the
    // methods' 16 (WardSettings::direct_samples; a knob of this bench only): their per-pixel direct
    // light is their render cost and, with many lights, their noise; ARIC's is in its records.
    for (const std::string m : {"mdic", "hmdic"})
      for (const double direct : numbers(ward_direct)) {
        if (!wanted(m)) break;
        CacheParams p;
        p.record_samples = record_samples;
        p.a = 0.25;
        WardSettings ws = wardSettingsFor(scene, p, rs.seed, m == "hmdic" ? WardVariant::HMDIC : WardVariant::MDIC);
        ws.direct_samples = int(direct);
        WardCache c(scene, ws);
        tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
        RenderSettings r = rs;
        r.spp = cache_spp;
        uint64_t rays = 0;
        CacheRenderStats rst;
        const auto t0 = std::chrono::steady_clock::now();
        c.fillFromCamera(scene, tracer, scene.camera, arena, &rays);
        c.fillFromRenderSamples(scene, tracer, scene.camera, r, arena, &rays);
        const double fill = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const Image img = c.render(scene, tracer, scene.camera, r, arena, &rst);
        std::vector<double> renders{rst.seconds};
        for (int k = 1; k < render_repeats; ++k) {
          CacheRenderStats again;
          c.render(scene, tracer, scene.camera, r, arena, &again);
          renders.push_back(again.seconds);
        }
        Row row;
        row.scene = name;
        row.method = m + "-direct";
        row.setting = "a=0.25 direct=" + std::to_string(int(direct));
        row.records = double(c.records().size());
        row.memory = double(c.memoryBytes());
        row.fill = fill;
        row.render = median(renders);
        row.total = fill + row.render;
        keep(row, img);
      }
    plot(rows, name, out + "/cache_vs_error_" + name + ".png", false);
    plot(rows, name, out + "/cache_vs_error_" + name + "_away_from_emitters.png", true);
  }
  return 0;
}
