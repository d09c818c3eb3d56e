#pragma once
// The tiled, parallel pixel loop shared by the path tracers and the cache renders: 16x16 tiles
// under TBB (honouring RenderSettings::threads), per-pixel sample streams so the image is identical
// for any thread count, non-finite samples rejected and counted, progress/cancel per tile.
// `Tracer` needs `Spectrum Li(const Ray&, Sampler&, uint64_t* rays) const` (a template, so the hot
// loop makes no virtual calls).
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <mutex>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/camera.h"
#include "core/film.h"
#include "core/integrator.h"
#include "core/sampler.h"

namespace smokevis {

// Per-tile counters of the loop below, summed over the tiles.
struct TileCounters {
  uint64_t rays = 0;      // rays cast (the sample function counts them)
  uint64_t misses = 0;    // whatever the sample function counts as a miss (cache renders)
  uint64_t rejected = 0;  // non-finite samples (counted by the loop)
};

// The tile loop itself, for any per-sample shading: `sample(x, y, s, sampler, counters, &L)` writes
// sample s of pixel (x, y) into L (false: the sample adds nothing, e.g. a camera ray into the void,
// and L need not be written); the sampler is the tile's, the function starts the pixel sample
// itself. Non-finite L are rejected and counted; the pixel is the mean of its spp samples (box
// filter). Tiles run in `arena`.
template <typename SampleFn>
Image renderTileLoop(const Camera& camera, const RenderSettings& settings, tbb::task_arena& arena,
                     const ProgressCallback& progress, TileCounters* total, SampleFn&& sample) {
  const int W = camera.width, H = camera.height;
  Image img(W, H);
  constexpr int kTile = 16;
  const int tx = (W + kTile - 1) / kTile, ty = (H + kTile - 1) / kTile, ntiles = tx * ty;
  const int spp = std::max(1, settings.spp);
  std::atomic<uint64_t> rays{0}, misses{0}, rejected{0};
  std::atomic<int> done{0};
  std::atomic<bool> cancelled{false};
  std::mutex progress_mutex;

  auto renderTile = [&](int tile) {
    if (cancelled.load(std::memory_order_relaxed)) return;
    const int x0 = (tile % tx) * kTile, y0 = (tile / tx) * kTile;
    const int x1 = std::min(W, x0 + kTile), y1 = std::min(H, y0 + kTile);
    Sampler sampler(settings.seed);
    TileCounters tc;
    Spectrum L;  // once per tile, not zero-filled per sample: `sample` sets it whenever it returns true
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        std::array<double, kSpectrumBands> acc{};
        for (int s = 0; s < spp; ++s) {
          if (!sample(x, y, s, sampler, tc, &L)) continue;
          if (!L.isFinite()) {
            ++tc.rejected;
            continue;
          }
          for (int b = 0; b < kSpectrumBands; ++b) acc[b] += L[b];
        }
        Spectrum& px = img.at(x, y);
        for (int b = 0; b < kSpectrumBands; ++b) px[b] = float(acc[b] / spp);
      }
    rays += tc.rays;
    misses += tc.misses;
    rejected += tc.rejected;
    const int d = ++done;
    if (progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      if (!progress(double(d) / ntiles)) cancelled = true;
    }
  };

  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, ntiles, 1), [&](const tbb::blocked_range<int>& r) {
      for (int t = r.begin(); t != r.end(); ++t) renderTile(t);
    });
  });
  total->rays += rays;
  total->misses += misses;
  total->rejected += rejected;
  return img;
}

template <typename Tracer>
Image renderTiles(const Tracer& pt, const Camera& camera, const RenderSettings& settings, RenderStats* stats,
                  const ProgressCallback& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  tbb::task_arena arena(settings.threads > 0 ? settings.threads : tbb::task_arena::automatic);
  TileCounters total;
  const Camera::RayBasis basis = camera.rayBasis();  // once per render, not per camera ray
  Image img = renderTileLoop(camera, settings, arena, progress, &total,
                             [&](int x, int y, int s, Sampler& sampler, TileCounters& tc, Spectrum* L) {
                               sampler.startPixelSample(x, y, uint32_t(s));
                               const Vec2 u = sampler.get2D();
                               const Ray ray = camera.generateRay(basis, float(x) + u.x, float(y) + u.y);
                               *L = pt.Li(ray, sampler, &tc.rays);
                               return true;
                             });
  if (stats) {
    stats->rays = total.rays;
    stats->nonfinite_rejected = total.rejected;
    stats->wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return img;
}

}  // namespace smokevis
