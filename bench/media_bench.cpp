// Media benchmark (issue 3): smoke-corridor frame time and luminance relRMSE against spp, the
// majorant grid against one global majorant on the same image (on the corridor's uniform layer and
// on sparse smoke: dense puffs in otherwise clear air), cost against smoke density, and the Cornell
// box (no media) through the surface path tracer against the same scene forced through the
// volumetric path tracer, which is what renderPathTraced's dispatch on scene.media.empty() saves.
// Usage: media_bench [--size W] [--ref-spp N] [--time T] [--threads T] [--runs R]
//        [--part all|corridor|sparse|cornell]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "bench/bench_stats.h"
#include "core/geometry.h"
#include "core/image_compare.h"
#include "core/integrator.h"
#include "core/media.h"
#include "core/scene_loader.h"
#include "core/volpath.h"

#include <nlohmann/json.hpp>
#include <openvdb/openvdb.h>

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

using bench::median;

// Sparse smoke: Gaussian puffs sigma(x) = peak exp(-|x - c|^2 / (2 s^2)) (cut at 2.5 s) in 5 cm voxels,
// everywhere else clear air; the medium's region is the box of the puffs, most of the corridor.
struct Puff {
  Vec3 c;
  float s, peak;
};
MediumKeyframe puffKeyframe(const std::vector<Puff>& puffs) {
  openvdb::initialize();
  auto grid = openvdb::FloatGrid::create(0.0f);
  grid->setName("extinction");
  grid->setGridClass(openvdb::GRID_FOG_VOLUME);
  const double h = 0.05;
  auto xf = openvdb::math::Transform::createLinearTransform(h);
  xf->postTranslate(openvdb::Vec3d(0.5 * h));  // voxel (i,j,k) is the cell [i h, (i+1) h]^3
  grid->setTransform(xf);
  auto acc = grid->getAccessor();
  for (const Puff& p : puffs) {
    const float r = 2.5f * p.s;
    const openvdb::Coord lo(int(std::floor((p.c.x - r) / h)), int(std::floor((p.c.y - r) / h)), int(std::floor((p.c.z - r) / h)));
    const openvdb::Coord hi(int(std::ceil((p.c.x + r) / h)), int(std::ceil((p.c.y + r) / h)), int(std::ceil((p.c.z + r) / h)));
    for (int k = lo.z(); k <= hi.z(); ++k)
      for (int j = lo.y(); j <= hi.y(); ++j)
        for (int i = lo.x(); i <= hi.x(); ++i) {
          const openvdb::Vec3d w = xf->indexToWorld(openvdb::Coord(i, j, k));
          const Vec3 d{float(w.x()) - p.c.x, float(w.y()) - p.c.y, float(w.z()) - p.c.z};
          const float d2 = lengthSquared(d);
          if (d2 > r * r) continue;
          const openvdb::Coord ijk(i, j, k);
          acc.setValue(ijk, std::max(acc.getValue(ijk), p.peak * std::exp(-d2 / (2 * p.s * p.s))));
        }
  }
  MediumKeyframe kf;
  kf.time = 0;
  kf.grid = grid;
  kf.source = "media_bench puffs";
  return kf;
}
}  // namespace

int main(int argc, char** argv) {
  int width = 96, ref_spp = 256, threads = 0, runs = 5;
  float time = 90;
  std::string part = "all";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--size")) width = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--runs")) runs = std::max(1, std::atoi(argv[i + 1]));
    else if (!std::strcmp(argv[i], "--part")) part = argv[i + 1];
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
  if (part == "all" || part == "corridor") {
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
  }

  if (part == "all" || part == "sparse") {
    // The corridor's geometry and lights with sparse smoke instead of the layer: five dense puffs
    // (peak 8 1/m, s = 0.15 m: optical depth ~3 through a centre), albedo 0.8, flat spectrum.
    Scene p = loadScene(dir + "/scenes/smoke-corridor/scene.json");
    p.camera = s.camera;
    p.media.clear();
    auto m = Medium::heterogeneous("puffs", DensityQuantity::Extinction);
    m->addKeyframe(puffKeyframe({{{0.6f, 1.6f, 3.0f}, 0.15f, 8.0f},
                                 {{1.4f, 1.9f, 6.0f}, 0.15f, 8.0f},
                                 {{1.0f, 1.2f, 9.0f}, 0.15f, 8.0f},
                                 {{0.5f, 2.0f, 13.0f}, 0.15f, 8.0f},
                                 {{1.5f, 1.4f, 17.0f}, 0.15f, 8.0f}}));
    m->setAlbedo(Spectrum(0.8f));
    p.media.push_back(m);
    RayTracer rtp(p);
    const Bounds3& mb = m->bounds();
    std::printf("\n# sparse smoke: 5 puffs in the corridor, medium box (%.2f %.2f %.2f)-(%.2f %.2f %.2f) m, %dx%d, "
                "reference %d spp (seed 99, majorant grid)\n",
                mb.lo.x, mb.lo.y, mb.lo.z, mb.hi.x, mb.hi.y, mb.hi.z, p.camera.width, p.camera.height, ref_spp);
    const Image pref = render(p, rtp, ref_spp, 99, threads, 0, &secs);
    std::printf("reference: %.2f s\n", secs);
    // Same estimator, same spp, same seed; runs interleaved, medians.
    const int sv[2] = {8, 0};
    for (int spp : {4, 16}) {
      std::vector<double> t[2];
      double err[2] = {0, 0};
      for (int r = 0; r < runs; ++r)
        for (int k = 0; k < 2; ++k) {
          m->setMajorantSuperVoxel(sv[k]);
          const Image img = render(p, rtp, spp, 1, threads, 0, &secs);
          t[k].push_back(secs);
          err[k] = luminanceRelRMSE(img, pref);
        }
      const double tg = median(t[0]), tc = median(t[1]);
      std::printf("| %d | grid (8 voxels/cell) %.3f s, relRMSE %.4f | global %.3f s, relRMSE %.4f | speed-up %.2f |\n",
                  spp, tg, err[0], tc, err[1], tc / tg);
    }
    m->setMajorantSuperVoxel(8);
  }

  if (part == "all" || part == "cornell") {
    // Cornell box (no media): the surface path tracer, which renderPathTraced runs, against the same
    // scene forced through the volumetric path tracer (what the dispatch on scene.media.empty()
    // saves); runs interleaved, medians.
    Scene c = loadScene(dir + "/scenes/cornell-box/scene.json");
    c.camera.width = c.camera.height = 128;
    RayTracer rtc(c);
    RenderSettings rs;
    rs.spp = 16;
    rs.seed = 1;
    rs.threads = threads;
    std::vector<double> ts, tv;
    uint64_t rays_s = 0, rays_v = 0;
    Image is, iv;
    for (int r = 0; r < runs; ++r) {
      RenderStats st;
      is = renderPathTraced(c, rtc, c.camera, rs, &st);
      ts.push_back(st.wall_seconds);
      rays_s = st.rays;
      iv = renderVolPathTraced(c, rtc, c.camera, rs, &st);
      tv.push_back(st.wall_seconds);
      rays_v = st.rays;
    }
    const double ms = median(ts), mv = median(tv);
    std::printf("\nCornell box 128x128, 16 spp, no media, median of %d: surface pt (dispatch) %.3f s (%llu rays), "
                "volumetric pt forced %.3f s (%llu rays), ratio %.2f; relRMSE between the two images %.4f "
                "(two independent 16-spp estimates: noise)\n",
                runs, ms, (unsigned long long)rays_s, mv, (unsigned long long)rays_v, mv / ms, luminanceRelRMSE(iv, is));
  }
  return 0;
}
