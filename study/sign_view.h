#pragma once
// The observer's view of one sign, rendered: camera from the route point, spectral image through
// cache/render_methods.h (any method), sign/surround masks with obstructions removed by ray casting,
// rendered contrast, veiling luminance, and the frames (false colour, preview, EXR). This is what the
// study runner calls per (time, route point, sign); study/visibility_rendered.h has the image math,
// docs/visibility-rendered.md the definitions.
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "cache/render_methods.h"
#include "core/media.h"
#include "study/false_colour.h"
#include "study/visibility_rendered.h"
#include "study/visibility_rows.h"

namespace smokevis {

// Removes sign pixels whose primary ray (through the pixel centre) first hits something other than
// the sign object (an obstruction), and surround pixels whose primary ray hits the sign.
void applyOcclusion(SignMasks& masks, const Camera& camera, const RayTracer& tracer, const SignSurface& sign);

// Radiance arriving at ray.o along −ray.d (the path tracer's Li); `sample` indexes independent samples.
using RadianceFn = std::function<Spectrum(const Ray& ray, int x, int y, int sample)>;
// Li of the scene's reference path tracer (core/integrator.h) in the smoke at simulation time `time`,
// deterministic per (pixel, sample, seed). Returns an empty function if this build has no path
// tracer yet.
RadianceFn pathTracedRadiance(const Scene& scene, const RayTracer& tracer, uint64_t seed, float time);

struct VeilingEstimate {
  bool computed = false;
  double veil_sign = 0, veil_bg = 0;        // L_v = L − τ L_s averaged over the masks, cd/m²
  double surface_sign = 0, surface_bg = 0;  // luminance of L_s (the surfaces themselves), cd/m²
  double transmittance = 1;                 // Σ Y(τ L_s) / Σ Y(L_s) over the sign mask
  double intrinsic_contrast = 0;            // (L_s,sign − L_s,bg) / L_s,bg
};
// Veiling luminance by the decomposition L = τ L_s + L_v along each mask pixel's central ray:
// τ = transmittance(scene.media) eye → first surface, L_s = `radiance` of a ray starting just in front
// of that surface and pointing into it, averaged over `samples` samples. `image` is the rendered view.
VeilingEstimate estimateVeiling(const Scene& scene, const RayTracer& tracer, const Camera& camera, const Image& image,
                                const SignMasks& masks, float time, int samples, const RadianceFn& radiance,
                                uint64_t seed = 0);

struct SignViewParams {
  int width = 64, height = 64;
  Vec3 up{0, 1, 0};        // world up (scenes are y-up)
  float sign_fill = 0.4f;  // observerCamera
  std::string method = "pt";
  RenderSettings settings;  // spp, seed, time
  // The view is rendered this many times with independent seeds (derived from settings.seed), each
  // with ceil(spp / noise_renders) samples per pixel, so the cost stays that of one render at spp;
  // the image is their mean and the spread gives the contrast's standard error
  // (renderedContrast, study/visibility_rendered.h). >= 2 for an error estimate.
  int noise_renders = 4;
  CacheParams cache;
  MaskParams masks;
  ContrastParams contrast;
  bool occlusion = true;
  bool veiling = false;     // costs `veiling_samples` extra paths per mask pixel
  int veiling_samples = 16;
};

struct SignView {
  Camera camera;
  Image image;                   // mean of the noise_renders renders
  std::vector<float> luminance;  // cd/m², of `image`
  SignMasks masks;
  RenderedContrast contrast;
  VeilingEstimate veiling;
  nlohmann::json stats;  // the render method's stats (first render; wall_seconds, rays and
                         // nonfinite_rejected summed over the renders; noise_renders, spp_per_render)
};

// Seed of render k (0-based) of a sign view: k = 0 keeps `seed`, the others are hashed from it.
uint64_t noiseRenderSeed(uint64_t seed, int k);

SignView renderSignView(const Scene& scene, const RayTracer& tracer, const SignSurface& sign, const Vec3& eye,
                        const SignViewParams& params, CacheState* cache = nullptr);

// Fills the rendered columns of `row` (has_rendered, luminances, contrast and its standard error,
// the decision, veiling, and the Jin-equivalent distance from row.k_mean and row.distance_m, taken
// from the conservative |C| − z σ_C so that it reaches distance_m only for a "visible" row).
void fillRenderedColumns(VisibilityRow& row, const SignView& view, double v_max = 30.0);

struct FrameFiles {
  std::string false_colour, preview, exr;  // relative to the output folder ("frames/<stem>_fc.png", ...)
};
// Writes DIR/frames/<stem>_fc.png (false colour with the masks outlined), <stem>_preview.png (sRGB,
// auto-exposed) and <stem>.exr (spectral) and returns their relative paths; creates DIR/frames.
FrameFiles writeSignViewFrames(const SignView& view, const std::string& dir, const std::string& stem,
                               const FalseColourParams& false_colour = {}, bool exr = true);
void setFrameColumns(VisibilityRow& row, const FrameFiles& files);

}  // namespace smokevis
