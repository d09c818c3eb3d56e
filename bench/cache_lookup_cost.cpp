// Cost of one ARIC / Ward cache lookup against one ray cast (issue 4: "lookups must be cheap next
// to a ray cast"), on the Cornell box (--scene spot / office: bench/bench_scenes.h): fill the
// caches from the camera, then time, single-threaded, (a) closest-hit ray casts of the camera's
// pixel-centre rays, (b) ARIC lookups, (c) ARIC coverage tests (what the fill asks of every
// candidate), (d) MDIC and HMDIC lookups (indirect only) at those rays' hit points, (e) the ARIC
// render pass at 16 camera samples per pixel (ns per camera sample). Prints ns of
// thread CPU time per operation (median of the repeats), how many index candidates and
// contributing records an ARIC lookup sees, and a hash of the bits of every looked up value (equal
// hashes = bit-identical lookups, for checking an optimisation).
//   cache_lookup_cost [--size N] [--repeats R] [--only ray|aric|covered|mdic|hmdic|render]
//                     [--scene cornell|spot|office]
#include <algorithm>
#include <ctime>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <tbb/task_arena.h>

#include "bench/bench_scenes.h"
#include "cache/aric_cache.h"
#include "cache/cache_state.h"
#include "cache/render_methods.h"
#include "core/scene_loader.h"

using namespace smokevis;

namespace {
// FNV-1a over the bits of a spectrum (and a presence flag).
void hashSpectrum(uint64_t* h, bool ok, const Spectrum& e) {
  auto mix = [h](uint32_t x) {
    for (int i = 0; i < 4; ++i) {
      *h ^= (x >> (8 * i)) & 0xffu;
      *h *= 0x100000001b3ull;
    }
  };
  mix(ok ? 1u : 0u);
  if (!ok) return;
  for (float v : e.v) {
    uint32_t b;
    std::memcpy(&b, &v, 4);
    mix(b);
  }
}
}  // namespace

int main(int argc, char** argv) {
  int size = 64, repeats = 5;
  std::string only, scene_name = "cornell";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--size")) size = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--repeats")) repeats = std::max(1, std::atoi(argv[i + 1]));
    if (!std::strcmp(argv[i], "--only")) only = argv[i + 1];
    if (!std::strcmp(argv[i], "--scene")) scene_name = argv[i + 1];
  }
  auto want = [&](const char* what) { return only.empty() || only == what; };
  Scene scene = scene_name == "office" ? bench::officeScene(size)
                : scene_name == "spot"   ? bench::spotScene(size)
                                         : loadScene(std::string(SMOKEVIS_SOURCE_DIR) + "/scenes/cornell-box/scene.json");
  scene.camera.width = scene.camera.height = size;
  RayTracer tracer(scene);
  auto state = makeCacheState();
  RenderSettings rs;
  rs.spp = 1;
  CacheParams p;
  for (const char* m : {"aric", "mdic", "hmdic"}) {
    if (!only.empty() && only != "ray" && !(only == m || ((only == "covered" || only == "render") && std::string(m) == "aric"))) continue;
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
  // Thread CPU time, not wall time: on a shared machine a preempted repeat would count the other
  // processes' time.
  auto cpuNs = [] {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return double(ts.tv_sec) * 1e9 + double(ts.tv_nsec);
  };
  auto median = [&](auto&& body) {
    std::vector<double> t;
    for (int r = 0; r < repeats; ++r) {
      const double t0 = cpuNs();
      body();
      t.push_back((cpuNs() - t0) / double(hits.size()));
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
  };
  std::printf("%zu points, single thread, median of %d\n", hits.size(), repeats);
  double sink = 0;
  const double ray_ns = median([&] {
    for (const Ray& r : rays) {
      SurfaceHit h;
      sink += tracer.intersect(r, &h) ? h.t : 0;
    }
  });
  std::printf("ray cast (closest hit)  %8.0f ns\n", ray_ns);
  if (state->aric && want("aric")) {
    const AricCache& c = *state->aric;
    const double ns = median([&] {
      for (const PrimaryHit& h : hits) {
        Spectrum e;
        if (c.lookup(h.hit.p, h.n, &e)) sink += e[20];
      }
    });
    uint64_t hash = 0xcbf29ce484222325ull, cand = 0, used = 0, tested = 0;
    AricLookupParams lp;
    lp.alpha_max = c.settings().alpha_max;
    for (const PrimaryHit& h : hits) {
      Spectrum e(0.0f);
      const bool ok = c.lookup(h.hit.p, h.n, &e);
      hashSpectrum(&hash, ok, e);
      tested += c.zoneIndex().boxesTestedAt(h.hit.p);
      c.zoneIndex().forEachContaining(h.hit.p, [&](uint32_t id) {
        ++cand;
        float w;
        Spectrum v;
        used += aricContribution(c.records()[id], h.hit.p, h.n, lp, &w, &v) ? 1 : 0;
      });
    }
    const double np = double(hits.size());
    std::printf("ARIC lookup             %8.0f ns  (%.2f ray casts; %zu records; per lookup %.1f index boxes tested, %.1f "
                "contain the point, %.1f records used; hash %016llx)\n",
                ns, ns / ray_ns, c.records().size(), double(tested) / np, double(cand) / np, double(used) / np,
                (unsigned long long)hash);
  }
  if (state->aric && want("covered")) {
    const AricCache& c = *state->aric;
    const double ns = median([&] {
      for (const PrimaryHit& h : hits) sink += c.covered(h.hit.p, h.n) ? 1 : 0;
    });
    uint64_t n_cov = 0;
    for (const PrimaryHit& h : hits) n_cov += c.covered(h.hit.p, h.n) ? 1 : 0;
    std::printf("ARIC covered (fill)     %8.0f ns  (%.2f ray casts; %llu of %zu covered)\n", ns, ns / ray_ns,
                (unsigned long long)n_cov, hits.size());
  }
  for (const char* m : {"mdic", "hmdic"}) {
    const WardCache* c = std::string(m) == "mdic" ? state->mdic.get() : state->hmdic.get();
    if (!c || !want(m)) continue;
    const double ns = median([&] {
      for (const PrimaryHit& h : hits) {
        Spectrum e;
        if (c->lookup(h.hit.p, h.n, &e)) sink += e[20];
      }
    });
    uint64_t hash = 0xcbf29ce484222325ull;
    for (const PrimaryHit& h : hits) {
      Spectrum e(0.0f);
      const bool ok = c->lookup(h.hit.p, h.n, &e);
      hashSpectrum(&hash, ok, e);
    }
    std::printf("%-5s lookup (indirect)  %8.0f ns  (%.2f ray casts, %zu records; + direct light per pixel at render; hash %016llx)\n",
                std::string(m) == "mdic" ? "MDIC" : "HMDIC", ns, ns / ray_ns, c->records().size(),
                (unsigned long long)hash);
  }
  // (e) The ARIC render pass itself, single-threaded at 16 camera samples per pixel (the
  // cache_vs_error setting): camera ray + lookup + shading + film, per camera sample, and the image's
  // hash.
  if (state->aric && want("render")) {
    const AricCache& c = *state->aric;
    RenderSettings r16;
    r16.spp = 16;
    r16.threads = 1;
    tbb::task_arena one(1);
    Image img;
    const double samples = double(size) * size * r16.spp;
    std::vector<double> t;
    for (int r = 0; r < repeats; ++r) {
      CacheRenderStats st;
      const double t0 = cpuNs();
      img = c.render(scene, tracer, scene.camera, r16, one, &st, {});
      t.push_back((cpuNs() - t0) / samples);
    }
    std::sort(t.begin(), t.end());
    uint64_t hash = 0xcbf29ce484222325ull;
    for (const Spectrum& px : img.pixels) hashSpectrum(&hash, true, px);
    std::printf("ARIC render, 16 spp     %8.0f ns per camera sample  (%.2f ray casts; image hash %016llx)\n",
                t[t.size() / 2], t[t.size() / 2] / ray_ns, (unsigned long long)hash);
  }
  return sink == 12345.678 ? 1 : 0;
}
