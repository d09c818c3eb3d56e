// Path-tracer throughput and convergence on the Cornell box (issue 2, "Benchmark"):
//  1. rays/s of `pt` (everything: sampling, shading, spectra, NEE, film) against raw Embree
//     rtcIntersect1 / rtcOccluded1 on the same ray distribution (the rays the path tracer cast,
//     recorded from a single-threaded pass, replayed with the same thread count), ratio — per wall
//     second and per CPU second of the process (the latter steadier on a shared machine);
//  2. time to reach 5 % and 1 % luminance relRMSE against a converged reference. The reference's own
//     noise is removed: with two independent references A, B (different seeds), relMSE_ref =
//     relMSE(A, B) / 2 and relRMSE_corrected = sqrt(relRMSE(test, A)^2 - relMSE_ref).
// Usage: pt_throughput [--scene S] [--threads T] [--size N] [--spp N] [--runs R] [--ref-size N]
//        [--ref-spp N] [--max-spp N]
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "bench/bench_stats.h"
#include "core/geometry.h"
#include "core/image_compare.h"
#include "core/integrator.h"
#include "core/scene_loader.h"

using namespace smokevis;

namespace {
double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
// CPU seconds of this process (all threads): on a shared machine the time others' processes take
// from ours does not count, so the CPU-time ratio is steadier than the wall-time one.
double cpuNow() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}
using bench::median;

// Raw Embree replay of recorded rays: rays/s.
double replayRaw(const RayTracer& rt, const std::vector<RayTracer::RecordedRay>& rays, int threads, uint64_t* hits,
                 double* cpu_rate) {
  RTCScene scene = static_cast<RTCScene>(rt.embreeScene());
  std::atomic<uint64_t> h{0};
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  const double t0 = now(), c0 = cpuNow();
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, rays.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
      uint64_t local = 0;
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      for (size_t i = r.begin(); i != r.end(); ++i) {
        const Ray& ray = rays[i].ray;
        if (rays[i].occlusion) {
          RTCRay q;
          q.org_x = ray.o.x; q.org_y = ray.o.y; q.org_z = ray.o.z;
          q.dir_x = ray.d.x; q.dir_y = ray.d.y; q.dir_z = ray.d.z;
          q.tnear = 0; q.tfar = ray.tmax; q.time = 0; q.mask = ~0u; q.id = 0; q.flags = 0;
          rtcOccluded1(scene, &ctx, &q);
          local += q.tfar < 0;
        } else {
          RTCRayHit q;
          q.ray.org_x = ray.o.x; q.ray.org_y = ray.o.y; q.ray.org_z = ray.o.z;
          q.ray.dir_x = ray.d.x; q.ray.dir_y = ray.d.y; q.ray.dir_z = ray.d.z;
          q.ray.tnear = 0; q.ray.tfar = ray.tmax; q.ray.time = 0; q.ray.mask = ~0u; q.ray.id = 0; q.ray.flags = 0;
          q.hit.geomID = RTC_INVALID_GEOMETRY_ID;
          q.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
          rtcIntersect1(scene, &ctx, &q);
          local += q.hit.geomID != RTC_INVALID_GEOMETRY_ID;
        }
      }
      h += local;
    });
  });
  const double dt = now() - t0;
  *cpu_rate = double(rays.size()) / (cpuNow() - c0);
  if (hits) *hits = h;
  return double(rays.size()) / dt;
}
}  // namespace

int main(int argc, char** argv) {
  std::string scene_path = std::string(SMOKEVIS_SOURCE_DIR) + "/scenes/cornell-box/scene.json";
  int threads = 0, size = 128, spp = 16, runs = 3, ref_size = 32, ref_spp = 4096, max_spp = 1024;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    const int v = std::atoi(argv[i + 1]);
    if (a == "--scene") scene_path = argv[i + 1];
    else if (a == "--threads") threads = v;
    else if (a == "--size") size = v;
    else if (a == "--spp") spp = v;
    else if (a == "--runs") runs = v;
    else if (a == "--ref-size") ref_size = v;
    else if (a == "--ref-spp") ref_spp = v;
    else if (a == "--max-spp") max_spp = v;
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  const Scene scene = loadScene(scene_path);
  const RayTracer rt(scene);
  const int nthreads = threads > 0 ? threads : tbb::info::default_concurrency();
  std::printf("scene %s, %zu triangles, threads %d\n", scene_path.c_str(), scene.mesh.triangles.size(), nthreads);

  // --- 1. throughput ---------------------------------------------------------------------------
  Camera cam = scene.camera;
  cam.width = size;
  cam.height = size;
  RenderSettings rs;
  rs.spp = spp;
  rs.threads = threads;
  std::vector<double> pt_rate, raw_rate, pt_cpu_rate, raw_cpu_rate;
  // Record the ray distribution once (single-threaded, 1/4 of the samples: same distribution).
  std::vector<RayTracer::RecordedRay> log;
  log.reserve(size_t(size) * size * std::max(1, spp / 4) * 12);
  {
    RenderSettings one = rs;
    one.threads = 1;
    one.spp = std::max(1, spp / 4);
    rt.setRecorder(&log);
    renderPathTraced(scene, rt, cam, one, nullptr);
    rt.setRecorder(nullptr);
  }
  size_t nocc = 0;
  for (const auto& r : log) nocc += r.occlusion;
  for (int run = 0; run < runs; ++run) {
    RenderStats st;
    const double c0 = cpuNow();
    renderPathTraced(scene, rt, cam, rs, &st);
    pt_cpu_rate.push_back(double(st.rays) / (cpuNow() - c0));
    pt_rate.push_back(double(st.rays) / st.wall_seconds);
    uint64_t hits = 0;
    double raw_cpu = 0;
    raw_rate.push_back(replayRaw(rt, log, threads, &hits, &raw_cpu));
    raw_cpu_rate.push_back(raw_cpu);
    std::printf("run %d: pt %.3f Mrays/s (%llu rays, %.2f s), raw Embree %.3f Mrays/s (%zu rays, %.1f%% shadow)\n", run,
                pt_rate.back() * 1e-6, (unsigned long long)st.rays, st.wall_seconds, raw_rate.back() * 1e-6, log.size(),
                100.0 * double(nocc) / double(log.size()));
  }
  const double mp = median(pt_rate), mr = median(raw_rate);
  std::printf("THROUGHPUT median: pt %.3f Mrays/s, raw Embree %.3f Mrays/s, ratio %.3f\n", mp * 1e-6, mr * 1e-6, mp / mr);
  const double cp = median(pt_cpu_rate), cr = median(raw_cpu_rate);
  std::printf("THROUGHPUT per CPU second, median: pt %.3f Mrays, raw Embree %.3f Mrays, ratio %.3f\n", cp * 1e-6,
              cr * 1e-6, cp / cr);

  // --- 2. convergence --------------------------------------------------------------------------
  if (ref_spp <= 0) return 0;
  Camera rc = scene.camera;
  rc.width = ref_size;
  rc.height = ref_size;
  RenderSettings ra = rs, rb = rs;
  ra.spp = rb.spp = ref_spp;
  ra.seed = 1000;
  rb.seed = 2000;
  const double tr = now();
  const Image refA = renderPathTraced(scene, rt, rc, ra, nullptr);
  const Image refB = renderPathTraced(scene, rt, rc, rb, nullptr);
  const double ab = luminanceRelRMSE(refA, refB);
  const double ref_mse = 0.5 * ab * ab;
  std::printf("reference: %dx%d, 2 x %d spp in %.1f s; relRMSE(A,B) %.4f -> reference noise %.4f\n", ref_size, ref_size,
              ref_spp, now() - tr, ab, std::sqrt(ref_mse));
  double t5 = -1, t1 = -1;
  int s5 = -1, s1 = -1;
  for (int n = 1; n <= max_spp; n *= 2) {
    std::vector<double> times, errs;
    for (int run = 0; run < runs; ++run) {
      RenderSettings r = rs;
      r.spp = n;
      r.seed = uint64_t(run + 1);
      RenderStats st;
      const Image img = renderPathTraced(scene, rt, rc, r, &st);
      const double e = luminanceRelRMSE(img, refA);
      times.push_back(st.wall_seconds);
      errs.push_back(std::sqrt(std::max(0.0, e * e - ref_mse)));
    }
    const double t = median(times), e = median(errs);
    std::printf("spp %5d: %.3f s, luminance relRMSE %.4f (corrected for reference noise)\n", n, t, e);
    if (e <= 0.05 && t5 < 0) { t5 = t; s5 = n; }
    if (e <= 0.01 && t1 < 0) { t1 = t; s1 = n; break; }
  }
  std::printf("CONVERGENCE %dx%d: 5%% at %d spp in %.3f s; 1%% at %d spp in %.3f s\n", ref_size, ref_size, s5, t5, s1, t1);
  return 0;
}
