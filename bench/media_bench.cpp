// Media benchmark (issue 3): smoke-corridor frame time and luminance relRMSE against spp, the
// majorant grid against one global majorant on the same image, cost against smoke density, and
// the Cornell box frame time (which must not change: no media => renderPathTraced never enters the
// volumetric code).
// Usage: media_bench [--size W] [--ref-spp N] [--time T] [--threads T]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include "core/geometry.h"
#include "core/image_compare.h"
#include "core/integrator.h"
#include "core/media.h"
#include "core/scene_loader.h"

#include <nlohmann/json.hpp>

using namespace smokevis;

namespace {
double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

Image render(const Scene& s, const RayTracer& rt, int spp, uint64_t seed, int threads, float time, double* secs) {
  RenderSettings rs;
  rs.spp = spp;
  rs.seed = seed;
  rs.threads = threads;
  rs.time = time;
  RenderStats st;
  const double t0 = now();
  Image img = renderPathTraced(s, rt, s.camera, rs, &st);
  *secs = now() - t0;
  return img;
}
}  // namespace

int main(int argc, char** argv) {
  int width = 96, ref_spp = 256, threads = 0;
  float time = 90;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--size")) width = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--ref-spp")) ref_spp = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--time")) time = float(std::atof(argv[i + 1]));
    else if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
  }
  const std::string dir = SMOKEVIS_SOURCE_DIR;
  Scene s = loadScene(dir + "/scenes/smoke-corridor/scene.json");
  s.camera.width = width;
  s.camera.height = width * 9 / 16;
  RayTracer rt(s);
  double secs = 0;
  std::printf("# smoke-corridor %dx%d, t = %.0f s, reference %d spp (seed 99)\n", s.camera.width, s.camera.height, time,
              ref_spp);
  const Image ref = render(s, rt, ref_spp, 99, threads, time, &secs);
  std::printf("reference: %.2f s\n", secs);
  std::printf("| spp | frame time (s) | luminance relRMSE |\n|---|---|---|\n");
  for (int spp : {1, 4, 16, 64}) {
    const Image img = render(s, rt, spp, 1, threads, time, &secs);
    std::printf("| %d | %.3f | %.4f |\n", spp, secs, luminanceRelRMSE(img, ref));
  }
  // Majorant grid vs one global majorant (same estimator, same image in expectation).
  std::printf("\n| majorant | frame time 16 spp (s) | relRMSE |\n|---|---|---|\n");
  for (int sv : {8, 0}) {
    for (auto& m : s.media) m->setMajorantSuperVoxel(sv);
    const Image img = render(s, rt, 16, 1, threads, time, &secs);
    std::printf("| %s | %.3f | %.4f |\n", sv ? "grid (8 voxels/cell)" : "global", secs, luminanceRelRMSE(img, ref));
  }
  for (auto& m : s.media) m->setMajorantSuperVoxel(8);
  // Cost against density: the same layers scaled.
  std::printf("\n| smoke layer extinction (1/m) | frame time 16 spp (s) |\n|---|---|\n");
  for (float k : {0.1f, 0.5f, 2.0f, 8.0f}) {
    // The grids hold extinction 0.5 1/m in the layer; read them as "soot density" with a mass
    // extinction of k / 0.5 to scale the whole field by k / 0.5.
    std::ifstream in(dir + "/scenes/smoke-corridor/scene.json");
    nlohmann::json j = nlohmann::json::parse(in);
    j["media"][0]["quantity"] = "soot_density";
    j["media"][0]["mass_extinction"] = k / 0.5f;
    Scene d = loadSceneFromString(j.dump(), dir + "/scenes/smoke-corridor", "scene.json");
    d.camera = s.camera;
    RayTracer rtd(d);
    render(d, rtd, 16, 1, threads, time, &secs);
    std::printf("| %.1f | %.3f |\n", k, secs);
  }
  // Cornell box: no media, plain path tracer.
  Scene c = loadScene(dir + "/scenes/cornell-box/scene.json");
  c.camera.width = c.camera.height = 128;
  RayTracer rtc(c);
  double best = 1e30;
  for (int r = 0; r < 3; ++r) {
    render(c, rtc, 16, 1, threads, 0, &secs);
    best = std::min(best, secs);
  }
  std::printf("\nCornell box 128x128, 16 spp (no media): %.3f s (best of 3)\n", best);
  return 0;
}
