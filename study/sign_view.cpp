#include "study/sign_view.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "core/error.h"
#include "core/film.h"
#include "core/geometry.h"
#include "core/integrator.h"
// Media transport (core/media.cpp) lands with core/majorant_grid.h; before it, no scene has media.
#if __has_include("core/majorant_grid.h")
#define SMOKEVIS_HAVE_MEDIA 1
#endif
#if __has_include("core/sampler.h")
#include "core/sampler.h"
#define SMOKEVIS_HAVE_SAMPLER 1
#endif

namespace smokevis {

void applyOcclusion(SignMasks& masks, const Camera& camera, const RayTracer& tracer, const SignSurface& sign) {
  const TriangleMesh& mesh = tracer.scene().mesh;
  for (int y = 0; y < masks.height; ++y)
    for (int x = 0; x < masks.width; ++x) {
      uint8_t& l = masks.label[size_t(y) * masks.width + x];
      if (l == uint8_t(MaskLabel::None)) continue;
      const Ray ray = camera.generateRay(float(x) + 0.5f, float(y) + 0.5f);
      SurfaceHit hit;
      const bool hits_sign = tracer.intersect(ray, &hit) && mesh.object[hit.tri] == sign.object_index;
      if (l == uint8_t(MaskLabel::Sign) && !hits_sign) {
        l = uint8_t(MaskLabel::None);
        --masks.sign_pixels;
        ++masks.occluded_sign_pixels;
      } else if (l == uint8_t(MaskLabel::Surround) && hits_sign) {
        l = uint8_t(MaskLabel::None);
        --masks.surround_pixels;
      }
    }
}

RadianceFn pathTracedRadiance(const Scene& scene, const RayTracer& tracer, uint64_t seed, float time) {
#ifdef SMOKEVIS_HAVE_SAMPLER
  auto pt = std::make_shared<PathTracer>(scene, tracer, time);
  return [pt, seed](const Ray& ray, int x, int y, int sample) {
    Sampler sampler(hashCombine(seed, 0x7e11u));
    sampler.startStream(Sampler::pixelStream(x, y), uint32_t(sample), 2);
    uint64_t rays = 0;
    return pt->Li(ray, sampler, &rays);
  };
#else
  (void)scene;
  (void)tracer;
  (void)seed;
  (void)time;
  return {};
#endif
}

namespace {
Spectrum transmittanceTo(const Scene& scene, const Vec3& a, const Vec3& b, float time, TrackingRng& rng) {
  if (scene.media.empty()) return Spectrum(1.0f);
#ifdef SMOKEVIS_HAVE_MEDIA
  return transmittance(scene.media, a, b, time, rng);
#else
  (void)a, (void)b, (void)time, (void)rng;
  throw InputError(scene.file, "/media", "this build has no participating-media transport");
#endif
}
}  // namespace

VeilingEstimate estimateVeiling(const Scene& scene, const RayTracer& tracer, const Camera& camera, const Image& image,
                                const SignMasks& masks, float time, int samples, const RadianceFn& radiance,
                                uint64_t seed) {
  VeilingEstimate v;
  if (!radiance || samples <= 0 || !masks.in_front) return v;
  double veil[3] = {0, 0, 0}, surf[3] = {0, 0, 0}, att_sign = 0;
  int n[3] = {0, 0, 0};
  for (int y = 0; y < masks.height; ++y)
    for (int x = 0; x < masks.width; ++x) {
      const int l = masks.label[size_t(y) * masks.width + x];
      if (l == 0) continue;
      const Ray ray = camera.generateRay(float(x) + 0.5f, float(y) + 0.5f);
      SurfaceHit hit;
      Spectrum tau_ls(0.0f), ls(0.0f);
      if (tracer.intersect(ray, &hit)) {
        const Vec3 n_eye = dot(hit.ng, ray.d) < 0 ? hit.ng : -hit.ng;
        const Ray probe{offsetRayOrigin(hit.p, n_eye), ray.d, kInfinity};
        TrackingRng rng(seed * 0x9e3779b97f4a7c15ull + ((uint64_t(uint32_t(y)) << 32) | uint32_t(x)), 0x5eedu);
        for (int s = 0; s < samples; ++s) {
          const Spectrum L = radiance(probe, x, y, s);
          const Spectrum tau = transmittanceTo(scene, ray.o, hit.p, time, rng);
          if (!L.isFinite() || !tau.isFinite()) continue;
          ls += L;
          tau_ls += tau * L;
        }
        ls /= float(samples);
        tau_ls /= float(samples);
      }
      const double pixel = photometric(image.at(x, y));
      if (!std::isfinite(pixel)) continue;
      veil[l] += pixel - photometric(tau_ls);
      surf[l] += photometric(ls);
      if (l == 1) att_sign += photometric(tau_ls);
      ++n[l];
    }
  if (n[1] == 0 || n[2] == 0) return v;
  v.computed = true;
  v.veil_sign = veil[1] / n[1];
  v.veil_bg = veil[2] / n[2];
  v.surface_sign = surf[1] / n[1];
  v.surface_bg = surf[2] / n[2];
  v.transmittance = surf[1] > 0 ? att_sign / surf[1] : 1.0;
  v.intrinsic_contrast = weberContrast(v.surface_sign, v.surface_bg);
  return v;
}

uint64_t noiseRenderSeed(uint64_t seed, int k) {
  if (k == 0) return seed;
  // splitmix64 of (seed, k): independent streams for the sampler (core/sampler.h hashes it again).
  uint64_t z = seed + 0x9e3779b97f4a7c15ull * uint64_t(k + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

SignView renderSignView(const Scene& scene, const RayTracer& tracer, const SignSurface& sign, const Vec3& eye,
                        const SignViewParams& p, CacheState* cache) {
  SignView view;
  view.camera = observerCamera(eye, sign, p.width, p.height, p.up, p.sign_fill);
  view.masks = signMasks(view.camera, sign, p.masks);
  if (p.occlusion && view.masks.in_front) applyOcclusion(view.masks, view.camera, tracer, sign);
  const int K = std::max(1, p.noise_renders);
  RenderSettings rs = p.settings;
  rs.spp = std::max(1, (p.settings.spp + K - 1) / K);
  std::vector<std::vector<float>> lum(static_cast<size_t>(K), std::vector<float>());
  for (int k = 0; k < K; ++k) {
    rs.seed = noiseRenderSeed(p.settings.seed, k);
    MethodResult r = renderWithMethod(p.method, scene, tracer, view.camera, rs, p.cache, cache);
    lum[size_t(k)] = luminanceMap(r.image);
    if (k == 0) {
      view.image = std::move(r.image);
      view.stats = std::move(r.stats);
      continue;
    }
    for (size_t i = 0; i < view.image.pixels.size(); ++i) view.image.pixels[i] += r.image.pixels[i];
    for (const char* key : {"wall_seconds", "rays", "nonfinite_rejected"}) {
      if (!view.stats.contains(key) || !r.stats.contains(key)) continue;
      nlohmann::json& a = view.stats[key];
      const nlohmann::json& b = r.stats[key];
      if (a.is_number_unsigned() && b.is_number_unsigned()) a = a.get<uint64_t>() + b.get<uint64_t>();
      else if (a.is_number_integer() && b.is_number_integer()) a = a.get<int64_t>() + b.get<int64_t>();
      else if (a.is_number() && b.is_number()) a = a.get<double>() + b.get<double>();
    }
  }
  if (K > 1)
    for (Spectrum& px : view.image.pixels) px /= float(K);
  view.stats["noise_renders"] = K;
  view.stats["spp_per_render"] = rs.spp;
  view.luminance = luminanceMap(view.image);
  view.contrast = renderedContrast(lum, view.masks, p.contrast);
  if (p.veiling && view.contrast.valid) {
    const RadianceFn li = pathTracedRadiance(scene, tracer, p.settings.seed, p.settings.time);
    view.veiling = estimateVeiling(scene, tracer, view.camera, view.image, view.masks, p.settings.time,
                                   p.veiling_samples, li, p.settings.seed);
  }
  return view;
}

void fillRenderedColumns(VisibilityRow& row, const SignView& view, double v_max) {
  const RenderedContrast& c = view.contrast;
  row.has_rendered = true;
  row.rendered_valid = c.valid;
  row.l_sign = c.l_sign;
  row.l_bg = c.l_bg;
  row.contrast = c.contrast;
  row.contrast_stderr = c.contrast_stderr;
  row.threshold = c.threshold;
  row.rendered_visible = c.visible;
  row.rendered_decision = decisionName(c.decision);
  row.decision_z = c.decision_z;
  row.noise_renders = c.renders;
  row.reason = c.reason;
  row.has_veiling = view.veiling.computed;
  row.veil_sign = view.veiling.veil_sign;
  row.veil_bg = view.veiling.veil_bg;
  row.transmittance = view.veiling.computed ? view.veiling.transmittance : 1.0;
  // From the lower confidence bound of |C|: it is >= distance_m exactly when the row is visible
  // (0 for no signal, dark masks and invalid views).
  const bool decided = c.decision == RenderedDecision::Visible || c.decision == RenderedDecision::NotVisible ||
                       (c.decision == RenderedDecision::Indeterminate && !c.dark_mask);
  const double c_low = std::max(0.0, std::fabs(c.contrast) - c.decision_z * c.contrast_stderr);
  row.rendered_visibility_m =
      c.valid && decided ? renderedVisibilityDistance(c_low, c.threshold, row.distance_m, row.k_mean, v_max) : 0.0;
}

FrameFiles writeSignViewFrames(const SignView& view, const std::string& dir, const std::string& stem,
                               const FalseColourParams& false_colour, bool exr) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "frames", ec);
  if (ec) throw InputError(dir, "frames", "cannot create the frames folder: " + ec.message());
  FrameFiles f;
  f.false_colour = "frames/" + stem + "_fc.png";
  f.preview = "frames/" + stem + "_preview.png";
  const FalseColourImage fc =
      falseColour(view.luminance, view.image.width, view.image.height, false_colour, &view.masks);
  writeFalseColourPng(fc, (fs::path(dir) / f.false_colour).string());
  writePng(view.image, (fs::path(dir) / f.preview).string(), std::numeric_limits<float>::quiet_NaN());
  if (exr) {
    f.exr = "frames/" + stem + ".exr";
    writeSpectralExr(view.image, (fs::path(dir) / f.exr).string());
  }
  return f;
}

void setFrameColumns(VisibilityRow& row, const FrameFiles& files) {
  row.frame_false_colour = files.false_colour;
  row.frame_preview = files.preview;
  row.frame_exr = files.exr;
}

}  // namespace smokevis
