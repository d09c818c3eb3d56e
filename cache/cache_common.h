#pragma once
// Pieces every surface cache shares: scene-scale defaults, the pixel loop that renders from a
// cache (Lambertian: L = rho/pi E + L_e at the first hit), camera projection and the record
// overlay (--records-png).
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <tbb/task_arena.h>

#include "core/camera.h"
#include "core/film.h"
#include "core/geometry.h"
#include "core/integrator.h"
#include "core/sampler.h"
#include "core/scene.h"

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

// Irradiance at a shading point for the pixel loop: returns false if the cache cannot answer
// (the loop then counts a miss and uses `fallback`).
// The camera ray of render sample `s` of pixel (x, y) at `spp` samples per pixel, exactly as
// renderFromIrradiance() generates it (spp = 1: the pixel centre; else a jittered position from the
// pixel's sampler stream). Leaves `sampler` at the dimension the shading code continues from.
Ray cameraSampleRay(const Camera& camera, Sampler& sampler, int x, int y, int s, int spp);
// The render's samples as fill candidates (pixel * spp + s): for each sample index s, the
// coarse-to-fine pixel batches of coarseToFineBatches(). Filling at these, after the pixel-centre
// passes, leaves no point the render shades uncovered (records from pixel centres alone left 2%
// (ARIC) to 19% (MDIC) of the jittered samples of the Cornell box without a record, which then
// fell back to relaxed zones or to zero: a 3-7% low bias; docs/method.md).
std::vector<std::vector<uint64_t>> renderSampleBatches(int width, int height, int spp);

using IrradianceFn = std::function<bool(const PrimaryHit& h, Sampler& sampler, uint64_t* rays, Spectrum* E)>;

struct CacheRenderStats {
  uint64_t rays = 0, misses = 0, nonfinite = 0;
  double seconds = 0;
};
// settings.spp jittered samples per pixel (box filter), pixel streams of core/sampler.h, TBB over
// 16x16 tiles in `arena`; deterministic for any thread count.
Image renderFromIrradiance(const Scene& scene, const RayTracer& tracer, const Camera& camera,
                           const RenderSettings& settings, tbb::task_arena& arena, const IrradianceFn& E,
                           const IrradianceFn& fallback, CacheRenderStats* st, const ProgressCallback& progress);

// Projects world point p to pixel coordinates; false if behind the camera.
bool projectToPixel(const Camera& camera, const Vec3& p, float* px, float* py);

// 8-bit sRGB of an image (auto exposure: 99th luminance percentile -> 1).
std::vector<unsigned char> tonemapRgb8(const Image& image);
// Draws on an RGB8 buffer.
void drawLine(std::vector<unsigned char>& rgb, int w, int h, float x0, float y0, float x1, float y1,
              const unsigned char c[3]);
void drawDot(std::vector<unsigned char>& rgb, int w, int h, float x, float y, int radius, const unsigned char c[3]);

}  // namespace smokevis
