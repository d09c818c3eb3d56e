// Cost of one ARIC / Ward cache lookup against one ray cast (issue 4: "lookups must be cheap next
// to a ray cast"), on the Cornell box: fill a cache from the camera, then time, single-threaded,
// (a) closest-hit ray casts of the camera's pixel-centre rays, (b) ARIC lookups and (c) Ward (MDIC)
// lookups at those rays' hit points. Prints ns per operation (median of 5 repeats).
//   cache_lookup_cost [--size N] [--repeats R]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <vector>

#include "cache/cache_state.h"
#include "cache/render_methods.h"
#include "core/scene_loader.h"

using namespace smokevis;

int main(int argc, char** argv) {
  int size = 64, repeats = 5;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--size")) size = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--repeats")) repeats = std::atoi(argv[i + 1]);
  }
  Scene scene = loadScene(std::string(SMOKEVIS_SOURCE_DIR) + "/scenes/cornell-box/scene.json");
  scene.camera.width = scene.camera.height = size;
  RayTracer tracer(scene);
  auto state = makeCacheState();
  RenderSettings rs;
  rs.spp = 1;
  CacheParams p;
  for (const char* m : {"aric", "mdic"}) {
    const MethodResult r = renderWithMethod(m, scene, tracer, scene.camera, rs, p, state.get());
    std::printf("%s: %d records, fill %.2f s\n", m, r.stats["records"].get<int>(), r.stats["fill_seconds"].get<double>());
  }
  std::vector<Ray> rays;
  std::vector<PrimaryHit> hits;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const Ray ray = scene.camera.generateRay(x + 0.5f, y + 0.5f);
      const PrimaryHit h = tracePrimary(tracer, ray);
      if (!h.valid) continue;
      rays.push_back(ray);
      hits.push_back(h);
    }
  using clk = std::chrono::steady_clock;
  auto median = [&](auto&& body) {
    std::vector<double> t;
    for (int r = 0; r < repeats; ++r) {
      const auto t0 = clk::now();
      body();
      t.push_back(std::chrono::duration<double, std::nano>(clk::now() - t0).count() / double(hits.size()));
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
  };
  double sink = 0;
  const double ray_ns = median([&] {
    for (const Ray& r : rays) {
      SurfaceHit h;
      sink += tracer.intersect(r, &h) ? h.t : 0;
    }
  });
  const double aric_ns = median([&] {
    for (const PrimaryHit& h : hits) {
      Spectrum e;
      if (state->aric->lookup(h.hit.p, h.n, &e)) sink += e[20];
    }
  });
  const double ward_ns = median([&] {
    for (const PrimaryHit& h : hits) {
      Spectrum e;
      if (state->mdic->lookup(h.hit.p, h.n, &e)) sink += e[20];
    }
  });
  std::printf("%zu points, single thread, median of %d\n", hits.size(), repeats);
  std::printf("ray cast (closest hit)  %8.0f ns\n", ray_ns);
  std::printf("ARIC lookup             %8.0f ns  (%.2f ray casts)\n", aric_ns, aric_ns / ray_ns);
  std::printf("MDIC lookup (indirect)  %8.0f ns  (%.2f ray casts; + direct light per pixel at render)\n", ward_ns,
              ward_ns / ray_ns);
  return sink == 12345.678 ? 1 : 0;
}
