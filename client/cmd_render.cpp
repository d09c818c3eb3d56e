// `smokevis render`: one image of a scene with a rendering method (pt = the reference path tracer,
// or a cache, through cache/render_methods.h), written as spectral EXR (+ PNG preview, + stats).
#include <cmath>
#include <fstream>
#include <iostream>
#include <limits>

#include "cache/render_methods.h"
#include "client/cli_util.h"
#include "client/commands.h"
#include "core/film.h"
#include "core/geometry.h"
#include "core/scene_loader.h"

namespace smokevis::client {
namespace {

struct RenderOptions {
  std::string scene, method = "pt", out, png, stats;
  int spp = 0, edge_spp = -1, width = 0, height = 0, threads = 0;  // spp 0: defaultSpp(method, scene)
  uint64_t seed = 0;
  double time = 0;
  double exposure = std::numeric_limits<double>::quiet_NaN();
  CacheParams cache;
  std::string volume_zone = volumeZoneName(VolumeZone::Adaptive);  // --volume-zone, checked by CLI11
};

// Samples per pixel when --spp is not given. `pt` needs many: each sample is one light path, and its
// noise falls as 1/sqrt(spp). A cache's render casts no light paths: a sample is a camera ray and a
// record lookup, so its samples only antialias what the camera sees (edges, textures) and, in smoke,
// average the in-scattered radiance along the ray; the records' own noise does not fall with them.
// docs/benchmarks.md "Default samples per pixel": on the smoke corridor aric at 4 spp is within 3 % of
// 64 spp's error at 1/4 of the time; on the Cornell box ARIC at 16 spp is within 1 % of 64 spp's.
int defaultSpp(const std::string& method, const Scene& scene) {
  if (method == "pt") return 64;
  return scene.media.empty() ? 16 : 4;
}

void runRender(const RenderOptions& o) {
  requireExtension(o.out, ".exr", "--out");
  requireWritableOutput(o.out, "--out");
  if (!o.png.empty()) {
    requireExtension(o.png, ".png", "--png");
    requireWritableOutput(o.png, "--png");
  }
  requireWritableOutput(o.stats, "--stats");
  requireWritableOutput(o.cache.records_png, "--records-png");
  Scene scene = loadCheckedScene(o.scene);
  const int spp = o.spp > 0 ? o.spp : defaultSpp(o.method, scene);
  Camera camera = scene.camera;
  if (o.width > 0) camera.width = o.width;
  if (o.height > 0) camera.height = o.height;
  if (o.width > 0 && o.height == 0 && scene.camera.width > 0)  // keep the aspect ratio
    camera.height = std::max(1, int(std::lround(double(o.width) * scene.camera.height / scene.camera.width)));
  if (o.height > 0 && o.width == 0 && scene.camera.height > 0)
    camera.width = std::max(1, int(std::lround(double(o.height) * scene.camera.width / scene.camera.height)));
  if (double(camera.width) * camera.height > double(1 << 26))  // the scene file's limit (docs/scene-format.md)
    throw UsageError("--width/--height: at most 67108864 pixels (8192 x 8192), got " + std::to_string(camera.width) +
                     " x " + std::to_string(camera.height));
  const RayTracer tracer(scene);
  RenderSettings rs;
  rs.spp = spp;
  rs.edge_spp = o.edge_spp;
  rs.seed = o.seed;
  rs.threads = o.threads;
  rs.time = float(o.time);
  auto state = makeCacheState();
  ProgressBar bar("render " + o.method);
  MethodResult r = renderWithMethod(o.method, scene, tracer, camera, rs, o.cache, state.get(),
                                    [&](double f) { return bar(f); });
  writeSpectralExr(r.image, o.out);
  if (!o.png.empty()) writePng(r.image, o.png, float(o.exposure));
  nlohmann::json st = r.stats;
  st["method"] = o.method;
  st["spectral_bands"] = kSpectrumBands;
  st["width"] = camera.width;
  st["height"] = camera.height;
  st["spp"] = spp;
  st["seed"] = o.seed;
  st["threads"] = o.threads;
  st["time"] = o.time;
  st["scene"] = o.scene;
  st["out"] = o.out;
  if (!st.contains("wall_seconds")) st["wall_seconds"] = 0.0;
  if (!st.contains("rays")) st["rays"] = 0;
  if (!st.contains("nonfinite_rejected")) st["nonfinite_rejected"] = 0;
  const double wall = st["wall_seconds"].get<double>();
  if (wall > 0) st["rays_per_second"] = st["rays"].get<double>() / wall;
  const auto lum = luminanceOf(r.image);
  double mean = 0, mx = 0;
  for (float y : lum) {
    mean += y;
    mx = std::max(mx, double(y));
  }
  st["luminance_mean_cd_m2"] = lum.empty() ? 0.0 : mean / double(lum.size());
  st["luminance_max_cd_m2"] = mx;
  if (!o.stats.empty()) {
    std::ofstream f(o.stats);
    f << st.dump(2) << "\n";
    if (!f) throw UsageError("--stats " + o.stats + ": cannot write");
  }
  std::cout << "wrote " << o.out << (o.png.empty() ? "" : " and " + o.png) << (o.stats.empty() ? "" : " and " + o.stats)
            << " (" << camera.width << "x" << camera.height << ", " << spp << " spp, " << o.method << ", "
            << wall << " s)\n";
}

const CommandRegistration reg(10, [](CLI::App& app) {
  auto o = std::make_shared<RenderOptions>();
  auto* cmd = app.add_subcommand("render", "Render an image of a scene (spectral EXR + Y + RGB, PNG preview)");
  cmd->add_option("scene", o->scene, "Scene JSON (smokevis-scene/1)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--method", o->method, "Rendering method: pt (reference path tracer) or a cache (aric, mdic, hmdic)")
      ->capture_default_str();
  cmd->add_option("--spp", o->spp,
                  "Samples per pixel (default: 64 for pt; 16 for a cache, 4 for aric in a scene with smoke: a cache's "
                  "samples cast no light paths, docs/rendering.md)")
      ->check(CLI::Range(1, 1 << 24));
  cmd->add_option("--edge-spp", o->edge_spp,
                  "Cache renders: samples per pixel where a directly seen emitter's outline crosses it "
                  "(default -1: 16 x --spp, at most max(--spp, 1024); 0: none)")
      ->capture_default_str()
      ->check(CLI::Range(-1, 1 << 24));
  cmd->add_option("--width", o->width, "Image width in pixels (default: the scene camera's)")->check(CLI::Range(1, 16384));
  cmd->add_option("--height", o->height, "Image height in pixels (default: the scene camera's)")->check(CLI::Range(1, 16384));
  cmd->add_option("--seed", o->seed, "Random seed (same seed => same image for any thread count)")->capture_default_str();
  cmd->add_option("--threads", o->threads, "Worker threads (0 = all cores)")->capture_default_str()->check(CLI::Range(0, 4096));
  cmd->add_option("--time", o->time, "Simulation time in s (selects smoke keyframes)")->capture_default_str()->check(CLI::Range(0.0, 1e9));
  cmd->add_option("--out", o->out, "Output spectral OpenEXR (.exr)")->required();
  cmd->add_option("--png", o->png, "Also write a tone-mapped sRGB PNG preview");
  cmd->add_option("--exposure", o->exposure, "PNG exposure in stops (scale 2^EV on cd/m^2); default: auto (99th percentile -> 1)");
  cmd->add_option("--stats", o->stats, "Write run statistics as JSON");
  auto* g = cmd->add_option_group("cache", "Cache parameters (methods aric, mdic, hmdic)");
  g->add_option("--rho", o->cache.rho, "ARIC illumination-change tolerance (relative; surface records in a scene with smoke: half of it)")->capture_default_str()->check(CLI::Range(1e-6, 10.0));
  g->add_option("--alpha-max", o->cache.alpha_max_deg, "Largest normal deviation a record accepts, degrees")->capture_default_str()->check(CLI::Range(0.0, 90.0));
  g->add_option("--rmin", o->cache.rmin, "Smallest record zone, m (< 0: from the scene size)")->capture_default_str();
  g->add_option("--rmax", o->cache.rmax, "Largest record zone, m (< 0: from the scene size)")->capture_default_str();
  g->add_option("--record-samples", o->cache.record_samples, "Hemisphere samples per record (surface records in a scene with smoke: 4x)")->capture_default_str()->check(CLI::Range(1, 1 << 20));
  g->add_option("--a", o->cache.a, "Ward accuracy a (MDIC/HMDIC; the spherical volume zones' radius a R)")->capture_default_str()->check(CLI::Range(1e-6, 10.0));
  g->add_option("--chi", o->cache.chi, "Volume-record coverage tolerance")->capture_default_str()->check(CLI::Range(1e-6, 10.0));
  g->add_option("--volume-zone", o->volume_zone,
                "Volume-record zones: adaptive (18 axes, METHOD.md 3) or the spherical baselines sphere-min / "
                "sphere-harmonic (radius a R, R = the minimum / harmonic-mean surface distance of the record's samples)")
      ->capture_default_str()
      ->check(CLI::IsMember([] {
        std::vector<std::string> names;
        for (VolumeZone z : kVolumeZones) names.push_back(volumeZoneName(z));
        return names;
      }()));
  g->add_option("--records-png", o->cache.records_png, "Write the record overlay image (PNG)");
  cmd->callback([o] {
    o->cache.volume_zone = *parseVolumeZone(o->volume_zone);  // one of the IsMember spellings
    if (o->cache.rmin >= 0 && o->cache.rmax >= 0 && o->cache.rmin > o->cache.rmax)
      throw UsageError("--rmin " + std::to_string(o->cache.rmin) + " is larger than --rmax " + std::to_string(o->cache.rmax));
    runRender(*o);
  });
});

}  // namespace
}  // namespace smokevis::client
