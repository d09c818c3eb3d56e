#pragma once
// Pieces every surface cache shares: scene-scale defaults, the pixel loop that renders from a
// cache (Lambertian: L = rho/pi E + L_e at the first hit), camera projection and the record
// overlay (--records-png).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <tbb/task_arena.h>

#include "cache/fill_loop.h"
#include "core/camera.h"
#include "core/film.h"
#include "core/geometry.h"
#include "core/integrator.h"
#include "core/sampler.h"
#include "core/scene.h"
#include "core/tile_renderer.h"

namespace smokevis {

// Largest extent of the scene's bounding box (m).
float sceneExtent(const Scene& scene);
// Record radius clamps from the scene size when not given (< 0): [0.005, 0.32] x extent, the
// world-space clamp of Mitsuba 0.6's irradiance cache (Krivanek et al. 2006 defaults).
void defaultRadii(const Scene& scene, double rmin_in, double rmax_in, float* rmin, float* rmax);
// Size of one pixel's footprint at distance `dist` from the camera (m), on a surface facing it.
float pixelFootprint(const Camera& camera, float dist);

// First hit of a camera ray with the normal facing the viewer.
struct PrimaryHit {
  SurfaceHit hit;
  Vec3 n;  // geometric normal facing the ray origin
  bool valid = false;
};
PrimaryHit tracePrimary(const RayTracer& tracer, const Ray& ray);
// Whether the hit's material reflects any light. A black surface's radiance is its emission alone
// (L = rho/pi E + L_e with rho = 0), so the caches neither place camera records on it nor look one
// up there: a scene pays for records only where they show.
inline bool reflectsLight(const Scene& scene, const SurfaceHit& h) {
  return h.material < scene.materials.size() && !scene.materials[h.material].reflectance.isBlack();
}
// 1 for the camera's pixels within `margin` pixels of a pixel whose centre ray sees an emitter,
// else 0 (row-major): those pixels' error against a reference is mostly the camera samples'
// antialiasing of the emitter's edge, the same for every method, so the caches' benchmarks and
// tests also measure "away from emitters".
std::vector<uint8_t> pixelsNearEmitters(const RayTracer& tracer, const Camera& camera, int margin = 2);

// Irradiance at a shading point for the pixel loop: returns false if the cache cannot answer
// (the loop then counts a miss and uses `fallback`).
// The camera ray of render sample `s` of pixel (x, y) at `spp` samples per pixel, exactly as
// renderFromIrradiance() generates it (spp = 1: the pixel centre for s = 0; else, and for an edge
// pixel's further samples s >= spp, a jittered position from the pixel's sampler stream). Leaves
// `sampler` at the dimension the shading code continues from. `basis` = camera.rayBasis(),
// computed once per pass (the same rays as without it).
Ray cameraSampleRay(const Camera& camera, const Camera::RayBasis& basis, Sampler& sampler, int x, int y, int s,
                    int spp);
// The render's samples as fill candidates (pixel * spp + s): for each sample index s, the
// coarse-to-fine pixel batches of coarseToFineBatches(). Filling at these, after the pixel-centre
// passes, leaves no point the render shades uncovered (records from pixel centres alone left 2%
// (ARIC) to 19% (MDIC) of the jittered samples of the Cornell box without a record, which then
// fell back to relaxed zones or to zero: a 3-7% low bias; docs/method.md).
// The edge samples of the render (core/tile_renderer.h renderTileLoop: edgeSamplesPerPixel(rs)
// samples in all at the pixels edgePixels() picks from the samples' emitter hits) follow, as keys
// width * height * spp + pixel * edge_spp + s for s in [spp, edge_spp), edge pixels only; finding
// them traces the render's first camera rays (in `arena`). Without edge samples, exactly the keys
// pixel * spp + s.
std::vector<std::vector<uint64_t>> renderSampleBatches(const RayTracer& tracer, const Camera& camera,
                                                       const RenderSettings& rs, tbb::task_arena& arena);
// Pixel and sample index of a renderSampleBatches() key.
void renderSampleOf(uint64_t key, const Camera& camera, const RenderSettings& rs, uint32_t* pixel, int* s);

// A fill candidate: a surface point, the smallest record size there, the record's sample stream
// key and the rays cast to find it (1 for a camera ray, 0 for a given point).
struct FillCandidate {
  Vec3 p, n;
  float floor = 0;
  uint64_t key = 0;
  uint32_t rays = 0;
  bool valid = false;
};
// Candidate generators for fillAtCandidates(); `floor(dist)` is the record floor at camera
// distance dist. Pixel centres: key = pixel index, stream key = pixel.
template <class FloorFn>
auto pixelCentreCandidates(const RayTracer& tracer, const Camera& camera, FloorFn floor) {
  return [&tracer, &camera, floor](uint32_t pix) {
    FillCandidate c;
    c.rays = 1;
    const int W = camera.width;
    const PrimaryHit h = tracePrimary(tracer, camera.generateRay(float(pix % W) + 0.5f, float(pix / W) + 0.5f));
    if (!h.valid || !reflectsLight(tracer.scene(), h.hit)) return c;
    c.p = h.hit.p;
    c.n = h.n;
    c.floor = floor(h.hit.t);
    c.key = pix;
    c.valid = true;
    return c;
  };
}
// The render's own samples (renderSampleBatches keys; the rays of cameraSampleRay),
// stream key (2 << 40) + key.
template <class FloorFn>
auto renderSampleCandidates(const RayTracer& tracer, const Camera& camera, const RenderSettings& rs, FloorFn floor) {
  return [&tracer, &camera, &rs, floor, basis = camera.rayBasis()](uint64_t key) {
    FillCandidate c;
    c.rays = 1;
    const int W = camera.width, spp = std::max(1, rs.spp);
    uint32_t pix = 0;
    int s = 0;
    renderSampleOf(key, camera, rs, &pix, &s);
    Sampler sampler(rs.seed);
    const Ray ray = cameraSampleRay(camera, basis, sampler, int(pix % W), int(pix / W), s, spp);
    const PrimaryHit h = tracePrimary(tracer, ray);
    if (!h.valid || !reflectsLight(tracer.scene(), h.hit)) return c;
    c.p = h.hit.p;
    c.n = h.n;
    c.floor = floor(h.hit.t);
    c.key = (uint64_t(2) << 40) + key;
    c.valid = true;
    return c;
  };
}
// Given points (sensors) in order: key = index, stream key (1 << 40) + index, floor `floor`.
inline auto pointCandidates(const std::vector<Vec3>& p, const std::vector<Vec3>& n, float floor) {
  return [&p, &n, floor](uint32_t i) {
    FillCandidate c;
    c.p = p[i];
    c.n = n[i];
    c.floor = floor;
    c.key = (uint64_t(1) << 40) + i;
    c.valid = true;
    return c;
  };
}
// deterministicFill (cache/fill_loop.h) over such candidates, the same for every surface cache: a
// candidate is needed where it is valid and `covered(c)` is false, `make(c, &record)` builds the
// record (and counts its rays, the candidate's own c.rays included), `insert` keeps it, dropped if
// an earlier record of its batch already covers the candidate. Adds c.rays per candidate checked
// to *rays.
template <class Rec, class Key, class CandFn, class CoveredFn, class MakeFn, class InsertFn>
FillStats fillAtCandidates(const std::vector<std::vector<Key>>& batches, CandFn&& candidate, CoveredFn&& covered,
                           MakeFn&& make, InsertFn&& insert, std::atomic<uint64_t>* rays, tbb::task_arena* arena,
                           const std::function<bool(double)>& progress = {}) {
  auto needs = [&](const Key& k) {
    const FillCandidate c = candidate(k);
    *rays += c.rays;
    return c.valid && !covered(c);
  };
  auto mk = [&](const Key& k, Rec* R) { return make(candidate(k), R); };
  auto still = [&](const Key& k) { return !covered(candidate(k)); };
  return deterministicFill<Rec>(batches, needs, mk, still, insert, arena, progress);
}

struct CacheRenderStats {
  uint64_t rays = 0, misses = 0, nonfinite = 0;
  uint64_t edge_pixels = 0, edge_samples = 0;  // edge samples (core/tile_renderer.h renderTileLoop)
  double seconds = 0;
};
// settings.spp jittered samples per pixel (box filter; more at emitters' outlines,
// settings.edge_spp), pixel streams of core/sampler.h, TBB over 16x16 tiles in `arena`;
// deterministic for any thread count. E and fallback: bool(const PrimaryHit& h, Sampler& sampler,
// uint64_t* rays, Spectrum* E), the cache's irradiance at h (false: none; fallback is asked then);
// template parameters, not std::function, so the per-sample calls are direct.
template <class IrradianceFn, class FallbackFn>
Image renderFromIrradiance(const Scene& scene, const RayTracer& tracer, const Camera& camera,
                           const RenderSettings& settings, tbb::task_arena& arena, const IrradianceFn& E,
                           const FallbackFn& fallback, CacheRenderStats* st, const ProgressCallback& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const int spp = std::max(1, settings.spp);
  TileCounters total;
  const Camera::RayBasis basis = camera.rayBasis();
  Image img = renderTileLoop(camera, settings, arena, progress, &total,
                             [&](int x, int y, int s, Sampler& sampler, TileCounters& tc, Spectrum* out) {
                               const Ray ray = cameraSampleRay(camera, basis, sampler, x, y, s, spp);
                               ++tc.rays;
                               const PrimaryHit h = tracePrimary(tracer, ray);
                               if (!h.valid) return false;
                               Spectrum L(0.0f);
                               tc.emitter = h.hit.light >= 0;
                               if (h.hit.light >= 0) L = areaRadiance(scene.lights[h.hit.light], h.hit.ng, -ray.d);
                               if (!reflectsLight(scene, h.hit)) {
                                 *out = L;
                                 return true;
                               }
                               Spectrum e;
                               if (!E(h, sampler, &tc.rays, &e)) {
                                 ++tc.misses;
                                 if (!fallback(h, sampler, &tc.rays, &e)) e = Spectrum(0.0f);
                               }
                               L += scene.materials[h.hit.material].reflectance * e * kInvPi;
                               *out = L;
                               return true;
                             });
  st->rays += total.rays;
  st->misses += total.misses;
  st->nonfinite += total.rejected;
  st->edge_pixels += total.edge_pixels;
  st->edge_samples += total.edge_samples;
  st->seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return img;
}

// Projects world point p to pixel coordinates; false if behind the camera.
bool projectToPixel(const Camera& camera, const Vec3& p, float* px, float* py);

// 8-bit sRGB of an image (auto exposure: 99th luminance percentile -> 1).
std::vector<unsigned char> tonemapRgb8(const Image& image);
// Draws on an RGB8 buffer.
void drawLine(std::vector<unsigned char>& rgb, int w, int h, float x0, float y0, float x1, float y1,
              const unsigned char c[3]);
void drawDot(std::vector<unsigned char>& rgb, int w, int h, float x, float y, int radius, const unsigned char c[3]);

}  // namespace smokevis
