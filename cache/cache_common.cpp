#include "cache/cache_common.h"

#include <algorithm>
#include <cmath>

#include "cache/fill_loop.h"
#include "core/tile_renderer.h"

namespace smokevis {

float sceneExtent(const Scene& scene) {
  const Bounds3 b = scene.bounds();
  if (b.empty()) return 1.0f;
  const Vec3 d = b.diagonal();
  return std::max(std::max(d.x, d.y), std::max(d.z, 1e-6f));
}

void defaultRadii(const Scene& scene, double rmin_in, double rmax_in, float* rmin, float* rmax) {
  const float e = sceneExtent(scene);
  *rmin = rmin_in > 0 ? float(rmin_in) : 0.005f * e;
  *rmax = rmax_in > 0 ? float(rmax_in) : 0.32f * e;
  if (*rmax < *rmin) *rmax = *rmin;
}

float pixelFootprint(const Camera& camera, float dist) {
  const float t = std::tan(0.5f * camera.vfov_degrees * kPi / 180.0f);
  return dist * 2.0f * t / float(std::max(camera.height, 1));
}

PrimaryHit tracePrimary(const RayTracer& tracer, const Ray& ray) {
  PrimaryHit h;
  if (!tracer.intersect(ray, &h.hit)) return h;
  h.n = faceForward(h.hit.ng, -ray.d);
  h.valid = true;
  return h;
}

std::vector<uint8_t> pixelsNearEmitters(const RayTracer& tracer, const Camera& camera, int margin) {
  const int W = camera.width, H = camera.height;
  std::vector<uint8_t> near(size_t(W) * H, 0);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      SurfaceHit h;
      if (!tracer.intersect(camera.generateRay(x + 0.5f, y + 0.5f), &h) || h.light < 0) continue;
      for (int dy = -margin; dy <= margin; ++dy)
        for (int dx = -margin; dx <= margin; ++dx)
          if (x + dx >= 0 && y + dy >= 0 && x + dx < W && y + dy < H) near[size_t(y + dy) * W + x + dx] = 1;
    }
  return near;
}

Ray cameraSampleRay(const Camera& camera, const Camera::RayBasis& basis, Sampler& sampler, int x, int y, int s,
                    int spp) {
  sampler.startPixelSample(x, y, uint32_t(s));
  const bool centre = spp == 1 && s == 0;  // an edge pixel's further samples are jittered
  const Vec2 u = centre ? Vec2{0.5f, 0.5f} : sampler.get2D();
  if (centre) sampler.setDimension(2);
  return camera.generateRay(basis, float(x) + u.x, float(y) + u.y);
}

std::vector<std::vector<uint64_t>> renderSampleBatches(const RayTracer& tracer, const Camera& camera,
                                                       const RenderSettings& rs, tbb::task_arena& arena) {
  // Sample index outermost: candidates of one batch are distinct pixels of one coarse-to-fine
  // sub-batch (>= 2 pixels apart), so a batch rarely computes two records for the same spot.
  std::vector<std::vector<uint64_t>> out;
  const int W = camera.width, H = camera.height, spp = std::max(1, rs.spp), edge_spp = edgeSamplesPerPixel(rs);
  const auto pixels = coarseToFineBatches(W, H);
  for (int s = 0; s < spp; ++s)
    for (const auto& b : pixels) {
      std::vector<uint64_t> c;
      c.reserve(b.size());
      for (uint32_t pix : b) c.push_back(uint64_t(pix) * uint64_t(spp) + uint64_t(s));
      out.push_back(std::move(c));
    }
  if (edge_spp <= spp) return out;
  // Which of the first samples see an emitter: the flags renderFromIrradiance's first pass sets.
  std::vector<uint8_t> seen(size_t(W) * size_t(H), 0);
  const Camera::RayBasis basis = camera.rayBasis();
  arena.execute([&] {
    tbb::parallel_for(0, H, [&](int y) {
      Sampler sampler(rs.seed);
      for (int x = 0; x < W; ++x) {
        uint8_t f = 0;
        for (int s = 0; s < spp; ++s) {
          const PrimaryHit h = tracePrimary(tracer, cameraSampleRay(camera, basis, sampler, x, y, s, spp));
          f |= emitterFlag(h.valid && h.hit.light >= 0);
        }
        seen[size_t(y) * W + x] = f;
      }
    });
  });
  bool any = false;
  const std::vector<uint8_t> edge = edgePixels(W, H, seen, &any);
  if (!any) return out;
  const uint64_t base = uint64_t(W) * uint64_t(H) * uint64_t(spp);
  for (int s = spp; s < edge_spp; ++s)
    for (const auto& b : pixels) {
      std::vector<uint64_t> c;
      for (uint32_t pix : b)
        if (edge[pix]) c.push_back(base + uint64_t(pix) * uint64_t(edge_spp) + uint64_t(s));
      if (!c.empty()) out.push_back(std::move(c));
    }
  return out;
}

void renderSampleOf(uint64_t key, const Camera& camera, const RenderSettings& rs, uint32_t* pixel, int* s) {
  const uint64_t spp = uint64_t(std::max(1, rs.spp));
  const uint64_t base = uint64_t(camera.width) * uint64_t(camera.height) * spp;
  if (key < base) {
    *pixel = uint32_t(key / spp);
    *s = int(key % spp);
    return;
  }
  const uint64_t e = uint64_t(edgeSamplesPerPixel(rs));
  *pixel = uint32_t((key - base) / e);
  *s = int((key - base) % e);
}

bool projectToPixel(const Camera& camera, const Vec3& p, float* px, float* py) {
  const Frame f = Frame::fromZY(camera.look_at - camera.position, camera.up);
  const Vec3 l = f.toLocal(p - camera.position);
  if (l.z <= 1e-6f) return false;
  const float t = std::tan(0.5f * camera.vfov_degrees * kPi / 180.0f);
  const float aspect = float(camera.width) / float(camera.height);
  const float sx = -l.x / l.z, sy = l.y / l.z;
  *px = (sx / (t * aspect) + 1.0f) * 0.5f * float(camera.width);
  *py = (1.0f - sy / t) * 0.5f * float(camera.height);
  return true;
}

std::vector<unsigned char> tonemapRgb8(const Image& image) {
  std::vector<float> Y;
  Y.reserve(image.pixels.size());
  for (const Spectrum& s : image.pixels) Y.push_back(float(photometric(s)));
  std::vector<float> sorted = Y;
  float k = 1.0f;
  if (!sorted.empty()) {
    const size_t i = size_t(0.99 * double(sorted.size() - 1));
    std::nth_element(sorted.begin(), sorted.begin() + long(i), sorted.end());
    if (sorted[i] > 0) k = 1.0f / sorted[i];
  }
  std::vector<unsigned char> rgb(image.pixels.size() * 3);
  auto enc = [](double v) {
    v = std::min(std::max(v, 0.0), 1.0);
    v = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
    return (unsigned char)std::lround(v * 255.0);
  };
  for (size_t i = 0; i < image.pixels.size(); ++i) {
    const RGB c = xyzToLinearSRGB(toXYZ(image.pixels[i]));
    rgb[3 * i] = enc(c.r * k);
    rgb[3 * i + 1] = enc(c.g * k);
    rgb[3 * i + 2] = enc(c.b * k);
  }
  return rgb;
}

void drawDot(std::vector<unsigned char>& rgb, int w, int h, float x, float y, int radius, const unsigned char c[3]) {
  const int cx = int(std::floor(x)), cy = int(std::floor(y));
  for (int dy = -radius; dy <= radius; ++dy)
    for (int dx = -radius; dx <= radius; ++dx) {
      const int X = cx + dx, Y = cy + dy;
      if (X < 0 || Y < 0 || X >= w || Y >= h || dx * dx + dy * dy > radius * radius) continue;
      for (int i = 0; i < 3; ++i) rgb[3 * (size_t(Y) * w + X) + i] = c[i];
    }
}

void drawLine(std::vector<unsigned char>& rgb, int w, int h, float x0, float y0, float x1, float y1,
              const unsigned char c[3]) {
  const float len = std::max(std::fabs(x1 - x0), std::fabs(y1 - y0));
  if (!(len < 1e5f)) return;
  const int n = std::max(1, int(std::ceil(len)));
  for (int i = 0; i <= n; ++i) {
    const float t = float(i) / float(n);
    const int X = int(std::floor(x0 + (x1 - x0) * t)), Y = int(std::floor(y0 + (y1 - y0) * t));
    if (X < 0 || Y < 0 || X >= w || Y >= h) continue;
    for (int k = 0; k < 3; ++k) rgb[3 * (size_t(Y) * w + X) + k] = c[k];
  }
}

}  // namespace smokevis
