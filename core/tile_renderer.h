#pragma once
// The tiled, parallel pixel loop shared by the surface and volumetric path tracers: 16x16 tiles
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

template <typename Tracer>
Image renderTiles(const Tracer& pt, const Camera& camera, const RenderSettings& settings, RenderStats* stats,
                  const ProgressCallback& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const int W = camera.width, H = camera.height;
  Image img(W, H);
  constexpr int kTile = 16;
  const int tx = (W + kTile - 1) / kTile, ty = (H + kTile - 1) / kTile, ntiles = tx * ty;
  const int spp = std::max(1, settings.spp);
  std::atomic<uint64_t> rays{0}, rejected{0};
  std::atomic<int> done{0};
  std::atomic<bool> cancelled{false};
  std::mutex progress_mutex;

  auto renderTile = [&](int tile) {
    if (cancelled.load(std::memory_order_relaxed)) return;
    const int x0 = (tile % tx) * kTile, y0 = (tile / tx) * kTile;
    const int x1 = std::min(W, x0 + kTile), y1 = std::min(H, y0 + kTile);
    Sampler sampler(settings.seed);
    uint64_t tile_rays = 0, tile_rejected = 0;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        std::array<double, kSpectrumBands> acc{};
        for (int s = 0; s < spp; ++s) {
          sampler.startPixelSample(x, y, uint32_t(s));
          const Vec2 u = sampler.get2D();
          const Ray ray = camera.generateRay(float(x) + u.x, float(y) + u.y);
          const Spectrum L = pt.Li(ray, sampler, &tile_rays);
          if (!L.isFinite()) {
            ++tile_rejected;
            continue;
          }
          for (int b = 0; b < kSpectrumBands; ++b) acc[b] += L[b];
        }
        Spectrum& px = img.at(x, y);
        for (int b = 0; b < kSpectrumBands; ++b) px[b] = float(acc[b] / spp);
      }
    rays += tile_rays;
    rejected += tile_rejected;
    const int d = ++done;
    if (progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      if (!progress(double(d) / ntiles)) cancelled = true;
    }
  };

  tbb::task_arena arena(settings.threads > 0 ? settings.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, ntiles, 1), [&](const tbb::blocked_range<int>& r) {
      for (int t = r.begin(); t != r.end(); ++t) renderTile(t);
    });
  });

  if (stats) {
    stats->rays = rays;
    stats->nonfinite_rejected = rejected;
    stats->wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return img;
}

}  // namespace smokevis
