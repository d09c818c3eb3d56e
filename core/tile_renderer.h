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
#include <type_traits>
#include <variant>
#include <vector>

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
  uint64_t edge_pixels = 0;   // pixels given edge samples (counted by the loop)
  uint64_t edge_samples = 0;  // the extra camera samples at them
  // Set by the sample function when this sample's camera ray sees an emitter directly (reset by the
  // loop before every sample); only renders that set it get edge samples (see renderTileLoop).
  bool emitter = false;
};

// Camera samples per pixel at the edges of directly seen emitters for RenderSettings::edge_spp
// (< 0: automatic, 16 x spp but at most max(spp, 1024); 0: none, i.e. spp), never fewer than spp.
inline int edgeSamplesPerPixel(const RenderSettings& s) {
  const int spp = std::max(1, s.spp);
  if (s.edge_spp == 0) return spp;
  if (s.edge_spp < 0) return std::max(spp, int(std::min<int64_t>(16 * int64_t(spp), std::max(spp, 1024))));
  return std::max(spp, s.edge_spp);
}

// A pixel's flags over its first samples: the OR of emitterFlag() of each (bit 0: some sample saw
// an emitter, bit 1: some did not). The render's first pass and the fill's search for the edge
// samples (cache/cache_common.cpp renderSampleBatches) both use it, so they pick the same pixels.
inline uint8_t emitterFlag(bool saw_emitter) { return saw_emitter ? 1 : 2; }

// The pixels that get edge samples, from the per-pixel flags above: those whose 3 x 3
// neighbourhood has both (1, else 0; row-major). *any: whether there is one.
inline std::vector<uint8_t> edgePixels(int W, int H, const std::vector<uint8_t>& seen, bool* any) {
  std::vector<uint8_t> edge(seen.size(), 0);
  *any = false;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      uint8_t f = 0;
      for (int dy = std::max(0, y - 1); dy <= std::min(H - 1, y + 1); ++dy)
        for (int dx = std::max(0, x - 1); dx <= std::min(W - 1, x + 1); ++dx) f |= seen[size_t(dy) * W + dx];
      if (f == 3) {
        edge[size_t(y) * W + x] = 1;
        *any = true;
      }
    }
  return edge;
}

// The tile loop itself, for any per-sample shading: `sample(x, y, s, sampler, counters, &L)` writes
// sample s of pixel (x, y) into L (false: the sample adds nothing, e.g. a camera ray into the void,
// and L need not be written); the sampler is the tile's, the function starts the pixel sample
// itself. Non-finite L are rejected and counted; the pixel is the mean of its samples (box filter).
// Tiles run in `arena`.
//
// Edge samples ([choice] docs/method.md "Edge samples"): where the sample function reports which
// samples see an emitter (TileCounters::emitter), a second pass gives every pixel whose 3 x 3
// neighbourhood has samples on both sides of an emitter's outline edgeSamplesPerPixel() samples in
// all (samples spp, spp + 1, ...: the same per-pixel sequence continued, so the first 2^m stay
// stratified). An emitter is far brighter than what surrounds it, so the few pixels its outline
// crosses carry most of a cache render's whole-image error at a few samples per pixel; the cache
// renders' samples cost lookups only, so these pixels can take many more. Deterministic: which
// pixels get them depends only on the first pass.
//
// TileState (optional): made once per tile and passed as `sample(x, y, s, sampler, counters, state,
// &L)` to a sample function that takes it: buffers the samples of a tile reuse, so that they do not
// allocate per sample. It must not carry values from one sample to the next (the image would depend
// on the tiling).
template <typename TileState = std::monostate, typename SampleFn>
Image renderTileLoop(const Camera& camera, const RenderSettings& settings, tbb::task_arena& arena,
                     const ProgressCallback& progress, TileCounters* total, SampleFn&& sample) {
  const int W = camera.width, H = camera.height;
  Image img(W, H);
  constexpr int kTile = 16;
  const int tx = (W + kTile - 1) / kTile, ty = (H + kTile - 1) / kTile, ntiles = tx * ty;
  const int spp = std::max(1, settings.spp);
  const int edge_spp = edgeSamplesPerPixel(settings);
  // Per pixel: the OR of emitterFlag() over its first spp samples (first pass only).
  std::vector<uint8_t> seen(edge_spp > spp ? size_t(W) * size_t(H) : 0, 0);
  std::vector<uint8_t> edge;  // pixels that get edge samples (second pass)
  std::atomic<uint64_t> rays{0}, misses{0}, rejected{0}, edge_pixels{0}, edge_samples{0};
  std::atomic<int> done{0};
  std::atomic<bool> cancelled{false};
  std::mutex progress_mutex;
  const double pass1_share = seen.empty() ? 1.0 : 0.9;

  // Samples [s0, s1) of every pixel of the tile (second pass: of its edge pixels), added to what
  // the pixel holds from samples [0, s0).
  auto renderTile = [&](int tile, int s0, int s1) {
    if (cancelled.load(std::memory_order_relaxed)) return;
    const int x0 = (tile % tx) * kTile, y0 = (tile / tx) * kTile;
    const int x1 = std::min(W, x0 + kTile), y1 = std::min(H, y0 + kTile);
    const bool second = s0 > 0;
    Sampler sampler(settings.seed);
    TileCounters tc;
    [[maybe_unused]] TileState state;
    Spectrum L;  // once per tile, not zero-filled per sample: `sample` sets it whenever it returns true
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const size_t i = size_t(y) * size_t(W) + size_t(x);
        if (second && !edge[i]) continue;
        std::array<double, kSpectrumBands> acc{};
        uint8_t flags = 0;
        for (int s = s0; s < s1; ++s) {
          tc.emitter = false;
          bool got;
          if constexpr (std::is_invocable_v<SampleFn&, int, int, int, Sampler&, TileCounters&, TileState&, Spectrum*>)
            got = sample(x, y, s, sampler, tc, state, &L);
          else
            got = sample(x, y, s, sampler, tc, &L);
          flags |= emitterFlag(tc.emitter);
          if (!got) continue;
          if (!L.isFinite()) {
            ++tc.rejected;
            continue;
          }
          for (int b = 0; b < kSpectrumBands; ++b) acc[b] += L[b];
        }
        Spectrum& px = img.at(x, y);
        if (!second) {
          for (int b = 0; b < kSpectrumBands; ++b) px[b] = float(acc[b] / spp);
          if (!seen.empty()) seen[i] = flags;
        } else {
          for (int b = 0; b < kSpectrumBands; ++b) px[b] = float((double(px[b]) * s0 + acc[b]) / s1);
          ++tc.edge_pixels;
          tc.edge_samples += uint64_t(s1 - s0);
        }
      }
    rays += tc.rays;
    misses += tc.misses;
    rejected += tc.rejected;
    edge_pixels += tc.edge_pixels;
    edge_samples += tc.edge_samples;
    const int d = ++done;
    if (progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      const double f = second ? pass1_share + (1.0 - pass1_share) * (d - ntiles) / ntiles : pass1_share * d / ntiles;
      if (!progress(std::min(1.0, f))) cancelled = true;
    }
  };
  auto pass = [&](int s0, int s1) {
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<int>(0, ntiles, 1), [&](const tbb::blocked_range<int>& r) {
        for (int t = r.begin(); t != r.end(); ++t) renderTile(t, s0, s1);
      });
    });
  };

  pass(0, spp);
  if (!seen.empty() && !cancelled) {
    bool any = false;
    edge = edgePixels(W, H, seen, &any);
    if (any) pass(spp, edge_spp);
  }
  if (progress && !cancelled && !seen.empty()) {  // the first pass ended at pass1_share
    std::lock_guard<std::mutex> lock(progress_mutex);
    progress(1.0);
  }
  total->rays += rays;
  total->misses += misses;
  total->rejected += rejected;
  total->edge_pixels += edge_pixels;
  total->edge_samples += edge_samples;
  return img;
}

template <typename Tracer>
Image renderTiles(const Tracer& pt, const Camera& camera, const RenderSettings& settings, RenderStats* stats,
                  const ProgressCallback& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  tbb::task_arena arena(settings.threads > 0 ? settings.threads : tbb::task_arena::automatic);
  TileCounters total;
  const Camera::RayBasis basis = camera.rayBasis();  // once per render, not per camera ray
  // No edge samples: the path tracers' camera samples are their light paths too (and Li does not
  // say whether the camera ray saw an emitter).
  RenderSettings rs = settings;
  rs.edge_spp = 0;
  Image img = renderTileLoop(camera, rs, arena, progress, &total,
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
