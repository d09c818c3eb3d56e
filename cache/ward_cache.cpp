#include "cache/ward_cache.h"

#include <algorithm>
#include <cmath>

#include "cache/record_codec.h"
#include "cache/record_sampling.h"

namespace smokevis {

namespace {
constexpr float kRelax = 1.5f;

Vec3 spectralDot(const Spectrum g[3], int b) { return {g[0][b], g[1][b], g[2][b]}; }
float photometricNorm(const Spectrum g[3]) {
  const double x = photometric(g[0]), y = photometric(g[1]), z = photometric(g[2]);
  return float(std::sqrt(x * x + y * y + z * z));
}
}  // namespace

bool WardRecord::isFinite() const {
  if (!smokevis::isFinite(p) || !E.isFinite() || !(R > 0) || !std::isfinite(R)) return false;
  for (int i = 0; i < 3; ++i)
    if (!gt[i].isFinite() || !gr[i].isFinite()) return false;
  return true;
}

WardCache::WardCache(const Scene& scene, const WardSettings& s) : s_(s) {
  Bounds3 b = scene.bounds();
  if (b.empty()) {
    b.expand({-1, -1, -1});
    b.expand({1, 1, 1});
  }
  const float m = kRelax * s.a * s.rmax * 1.1f + 1e-3f;
  b.lo = b.lo - Vec3{m, m, m};
  b.hi = b.hi + Vec3{m, m, m};
  index_.reset(b);
  zone_index_.reset(b);
}

Bounds3 WardCache::boundsOf(const WardRecord& r) const {
  const float e = kRelax * s_.a * r.R;
  Bounds3 b;
  b.lo = r.p - Vec3{e, e, e};
  b.hi = r.p + Vec3{e, e, e};
  return b;
}

bool WardCache::createRecord(const PathTracer& pt, const Vec3& p, const Vec3& n, uint64_t key, float r_floor,
                             WardRecord* R, uint64_t* rays) const {
  const Frame f = Frame::fromZ(n);
  HemisphereGather g;
  gatherHemisphere(pt, p, f, s_.samples, s_.seed, recordStream(key, 0), &g);
  *rays += g.rays;
  const int M = g.M, N = g.N;
  R->p = p;
  R->n = n;
  R->E = g.E;
  // Radii.
  float dmin = kInfinity;
  for (const HemisphereSample& h : g.s)
    if (h.cos_theta > 0.173f) dmin = std::min(dmin, h.dist);  // ray-leak guard: elevation > 10 deg
  R->rmin_hit = dmin;
  float rad = s_.variant == WardVariant::MDIC ? dmin : harmonicMeanDistance(g);
  // Gradients.
  Spectrum gt[3], gr[3];
  for (int i = 0; i < 3; ++i) gt[i] = gr[i] = Spectrum(0.0f);
  auto add = [&](Spectrum* g3, const Vec3& dir, const Spectrum& v) {
    for (int i = 0; i < 3; ++i) g3[i] += v * dir[i];
  };
  auto at = [&](int j, int k) -> const HemisphereSample& { return g.s[size_t(j) * N + ((k + N) % N)]; };
  const float cells = float(M * N);
  for (int k = 0; k < N; ++k) {
    const float phi_c = 2.0f * kPi * (float(k) + 0.5f) / float(N);
    const float phi_m = 2.0f * kPi * float(k) / float(N);
    const Vec3 uk = f.fromLocal({std::cos(phi_c), std::sin(phi_c), 0});
    const Vec3 vk = f.fromLocal({-std::sin(phi_m), std::cos(phi_m), 0});
    for (int j = 0; j < M; ++j) {
      const HemisphereSample& h = at(j, k);
      const float sin_m = std::sqrt(float(j) / float(M)), sin_p = std::sqrt(float(j + 1) / float(M));
      const float cos_m = std::sqrt(1.0f - sin_m * sin_m), cos_p = std::sqrt(std::max(0.0f, 1.0f - sin_p * sin_p));
      const float cos_t = h.cos_theta, sin_t = std::sqrt(std::max(0.0f, 1.0f - cos_t * cos_t));
      // Rotational: g = pi/(MN) sum L tan(theta) u(phi).
      const Vec3 inplane = h.wi - n * cos_t;
      add(gr, inplane * (kPi / (cells * std::max(cos_t, 1e-3f))), h.L);
      if (j >= 1) {
        const HemisphereSample& hm = at(j - 1, k);
        const float r = std::min(h.dist, hm.dist);
        if (std::isfinite(r) && r > 0)
          add(gt, uk * (2.0f * kPi * cos_m * cos_m * sin_m / (float(N) * r)), h.L - hm.L);
      }
      const HemisphereSample& hk = at(j, k - 1);
      const float r = std::min(h.dist, hk.dist);
      if (std::isfinite(r) && r > 0 && sin_t > 1e-4f)
        add(gt, vk * (cos_t * (cos_m - cos_p) / (sin_t * r)), h.L - hk.L);
    }
  }
  for (int i = 0; i < 3; ++i) {
    R->gt[i] = gt[i];
    R->gr[i] = Spectrum(0.0f);
  }
  // grad_r = n x g.
  for (int b = 0; b < kSpectrumBands; ++b) {
    const Vec3 gv = cross(n, spectralDot(gr, b));
    for (int i = 0; i < 3; ++i) R->gr[i][b] = gv[i];
  }
  if (s_.variant == WardVariant::HMDIC) {
    // Gradient limit (Krivanek et al. 2006): R <= E / |grad_t E|.
    const float gn = photometricNorm(R->gt);
    if (gn > 0) rad = std::min(rad, float(photometric(R->E)) / gn);
  }
  R->R = R->R0 = std::min(std::max(rad, r_floor), s_.rmax);
  // [choice] Gradient clamp: |grad_t E| R <= E, so the extrapolation over the zone never more than
  // doubles or zeroes E. HMDIC's radius limit already implies it; for MDIC it guards records whose
  // min(r) in the gradient formula is a near-zero corner distance (1/r gradients gave single
  // pixels 200x too bright in the small box once records were also made at jittered positions).
  const float gn = photometricNorm(R->gt), lim = float(photometric(R->E)) / R->R;
  if (gn > lim && gn > 0)
    for (Spectrum& g : R->gt) g = g * (lim / gn);
  return R->isFinite();
}

bool WardCache::weight(const WardRecord& r, const Vec3& p, const Vec3& n, float a, float* w) const {
  const float c = dot(n, r.n);
  if (c <= 0.0f) return false;
  const Vec3 d = p - r.p;
  const float dd = dot(d, d);
  // Cheap reject before the square roots: eps >= |p - x_R| / R >= a (1 + 5e-5) > a.
  if (dd > (a * r.R) * (a * r.R) * 1.0001f) return false;
  const float dist = std::sqrt(dd);  // = length(d)
  if (dot(d, n + r.n) * 0.5f < -0.05f * std::max(dist, 1e-6f)) return false;  // record in front of p
  const float eps = dist / r.R + std::sqrt(std::max(0.0f, 1.0f - c));
  if (!(eps < a)) return false;
  *w = eps > 1e-6f ? 1.0f / eps : 1e6f;
  return true;
}

void WardCache::accumulate(const WardRecord& r, const Vec3& p, const Vec3& n, float w, Spectrum* acc) const {
  // acc += w max(0, E_R + (n_R x n_p) . grad_r + (p - x_R) . grad_t), band by band.
  const Vec3 d = p - r.p;
  const Vec3 nx = cross(r.n, n);
  const float *e = r.E.v.data(), *r0 = r.gr[0].v.data(), *r1 = r.gr[1].v.data(), *r2 = r.gr[2].v.data();
  const float *t0 = r.gt[0].v.data(), *t1 = r.gt[1].v.data(), *t2 = r.gt[2].v.data();
  float* out = acc->v.data();
  for (int b = 0; b < kSpectrumBands; ++b) {
    float v = e[b] + ((nx.x * r0[b] + nx.y * r1[b] + nx.z * r2[b]) + (d.x * t0[b] + d.y * t1[b] + d.z * t2[b]));
    v = v > 0 ? v : 0.0f;
    out[b] += v * w;
  }
}

bool WardCache::lookup(const Vec3& p, const Vec3& n, Spectrum* E, float relax) const {
  const float a = s_.a * relax;
  float wsum = 0;
  Spectrum acc(0.0f);
  // Influence a R fits the zone boxes; a relaxed a (up to kRelax a R) needs the grown boxes.
  const RecordIndex& index = relax <= 1.0f ? zone_index_ : index_;
  index.forEachContaining(p, [&](uint32_t id) {
    const WardRecord& r = records_[id];
    float w;
    if (!weight(r, p, n, a, &w)) return;
    wsum += w;
    accumulate(r, p, n, w, &acc);
  });
  if (!(wsum > 0)) return false;
  *E = acc / wsum;
  return true;
}

void WardCache::insert(WardRecord&& R) {
  if (s_.variant == WardVariant::HMDIC) {
    // Adaptive caching [reconstruction, research/literature.md 1.4]: if the existing neighbours'
    // extrapolation at x_new (relaxed a) disagrees with the new value by more than the threshold,
    // the illumination varies faster than the radius assumes: halve it (at most twice).
    Spectrum ext;
    if (lookup(R.p, R.n, &ext, 2.0f)) {
      const double y = photometric(R.E), ye = photometric(ext);
      const double diff = std::fabs(ye - y) / std::max(y, 1e-30);
      if (diff > s_.adaptive_threshold) R.R *= 0.5f;
      if (diff > 2 * s_.adaptive_threshold) R.R *= 0.5f;
      R.R = std::max(R.R, s_.rmin);
      R.R0 = R.R;
    }
    // Neighbour clamping (triangle inequality), both ways.
    Bounds3 q;
    const float reach = R.R + s_.rmax;
    q.lo = R.p - Vec3{reach, reach, reach};
    q.hi = R.p + Vec3{reach, reach, reach};
    for (uint32_t id : index_.overlapping(q)) {
      WardRecord& o = records_[id];
      const float d = distance(o.p, R.p);
      if (d >= R.R + o.R) continue;
      R.R = std::min(R.R, o.R0 + d);
      o.R0 = std::min(o.R0, R.R + d);
      o.R = std::min(o.R, std::max(o.R0, s_.rmin));  // index box stays the old (larger) one
    }
  }
  R.id = uint32_t(records_.size());
  boxes_.push_back(boundsOf(R));
  insertIntoIndexes(R, boxes_.back());
  records_.push_back(std::move(R));
}

void WardCache::insertIntoIndexes(const WardRecord& R, const Bounds3& box) {
  // The zone box (influence a R; neighbour clamping only shrinks R later, widened against rounding
  // relative to R and to the coordinates) lies inside the grown one; both indexes visit a point's
  // records in id order (cache/record_index.h).
  const float ar = s_.a * R.R;
  const float m = std::max(std::max(std::fabs(R.p.x), std::fabs(R.p.y)), std::fabs(R.p.z));
  const float e = ar * 1.001f + 1e-6f * (m + ar);
  Bounds3 zb;
  zb.lo = R.p - Vec3{e, e, e};
  zb.hi = R.p + Vec3{e, e, e};
  zone_index_.insert(R.id, zb);
  index_.insert(R.id, box);
}

// Smallest radius from the camera: the record's *influence* (a R, where Ward's error reaches a) must
// span pixel_floor pixels, else records at pixel centres leave holes between them (docs/method.md).
float WardCache::pixelFloor(const Camera& camera, float dist) const {
  return std::min(std::max(s_.rmin, s_.pixel_floor * pixelFootprint(camera, dist) / s_.a), s_.rmax);
}

namespace {
// The fill over any candidate source (pixel centres, render samples, sensors).
template <class Key, class CandFn>
FillStats wardFill(WardCache& cache, const PathTracer& pt, const std::vector<std::vector<Key>>& batches,
                   CandFn&& candidate, tbb::task_arena& arena, uint64_t* rays_out, const ProgressCallback& progress) {
  std::atomic<uint64_t> rays{0};
  auto covered = [&](const FillCandidate& c) {
    Spectrum e;
    return cache.lookup(c.p, c.n, &e);
  };
  auto make = [&](const FillCandidate& c, WardRecord* R) {
    uint64_t r = c.rays;
    const bool ok = cache.createRecord(pt, c.p, c.n, c.key, c.floor, R, &r);
    rays += r;
    return ok;
  };
  auto ins = [&](WardRecord&& R) { cache.insert(std::move(R)); };
  const FillStats fs = fillAtCandidates<WardRecord>(batches, candidate, covered, make, ins, &rays, &arena, progress);
  *rays_out += rays;
  return fs;
}
}  // namespace

FillStats WardCache::fillFromCamera(const Scene& scene, const RayTracer& tracer, const Camera& camera,
                                    tbb::task_arena& arena, uint64_t* rays_out, const ProgressCallback& progress) {
  const PathTracer pt(scene, tracer);
  auto floor = [&](float dist) { return pixelFloor(camera, dist); };
  return wardFill(*this, pt, coarseToFineBatches(camera.width, camera.height),
                  pixelCentreCandidates(tracer, camera, floor), arena, rays_out, progress);
}

FillStats WardCache::fillFromRenderSamples(const Scene& scene, const RayTracer& tracer, const Camera& camera,
                                           const RenderSettings& rs, tbb::task_arena& arena, uint64_t* rays_out,
                                           const ProgressCallback& progress) {
  const PathTracer pt(scene, tracer);
  auto floor = [&](float dist) { return pixelFloor(camera, dist); };
  return wardFill(*this, pt, renderSampleBatches(tracer, camera, rs, arena),
                  renderSampleCandidates(tracer, camera, rs, floor), arena, rays_out, progress);
}

FillStats WardCache::fillAtPoints(const Scene& scene, const RayTracer& tracer, const std::vector<Vec3>& p,
                                  const std::vector<Vec3>& n, tbb::task_arena& arena, uint64_t* rays_out) {
  const PathTracer pt(scene, tracer);
  std::vector<std::vector<uint32_t>> batches(1);
  for (uint32_t i = 0; i < p.size(); ++i) batches[0].push_back(i);
  return wardFill(*this, pt, batches, pointCandidates(p, n, s_.rmin), arena, rays_out, {});
}

Image WardCache::render(const Scene& scene, const RayTracer& tracer, const Camera& camera, const RenderSettings& rs,
                        tbb::task_arena& arena, CacheRenderStats* st, const ProgressCallback& progress) const {
  const PathTracer pt(scene, tracer);
  const int spp = std::max(1, rs.spp);
  const int per = std::max(1, (s_.direct_samples + spp - 1) / spp);
  auto direct = [&](const PrimaryHit& h, Sampler& sampler, uint64_t* rays) {
    Spectrum d(0.0f);
    for (int i = 0; i < per; ++i) {
      sampler.setDimension(2 + 3 * uint32_t(i));
      d += pt.directIrradiance(h.hit.p, h.n, sampler, rays);
    }
    return d * (1.0f / float(per));
  };
  auto E = [&](const PrimaryHit& h, Sampler& sampler, uint64_t* rays, Spectrum* e) {
    Spectrum ind;
    if (!lookup(h.hit.p, h.n, &ind)) return false;
    *e = ind + direct(h, sampler, rays);
    return true;
  };
  auto fallback = [&](const PrimaryHit& h, Sampler& sampler, uint64_t* rays, Spectrum* e) {
    Spectrum ind;
    if (!lookup(h.hit.p, h.n, &ind, kRelax)) ind = Spectrum(0.0f);
    *e = ind + direct(h, sampler, rays);
    return true;
  };
  return renderFromIrradiance(scene, tracer, camera, rs, arena, E, fallback, st, progress);
}

void WardCache::writeRecordsPng(const Image& image, const Camera& camera, const RayTracer& tracer,
                                const std::string& path) const {
  std::vector<unsigned char> rgb = tonemapRgb8(image);
  const unsigned char c[3] = {255, 40, 40};
  for (const WardRecord& r : records_) {
    float x, y;
    if (!projectToPixel(camera, r.p, &x, &y)) continue;
    if (!tracer.visible(camera.position, offsetRayOrigin(r.p, r.n))) continue;
    drawDot(rgb, image.width, image.height, x, y, 1, c);
  }
  writePngRgb8(rgb, image.width, image.height, path);
}

// Payload layout (little endian): u32 layout version 1; settings; index world box; u64 count; per
// record p, n, E, gt[3], gr[3], R, R0, rmin_hit, id, index box.
namespace {
constexpr uint32_t kWardPayloadVersion = 1;
constexpr size_t kWardRecordBytes = 4 * (6 + 7 * kSpectrumBands + 3 + 1 + 6);
}  // namespace

void WardCache::serialize(RecordWriter& w) const {
  w.u<uint32_t>(kWardPayloadVersion);
  w.u<uint8_t>(s_.variant == WardVariant::HMDIC ? 1 : 0);
  w.f(s_.a);
  w.f(s_.rmin);
  w.f(s_.rmax);
  w.u<int32_t>(s_.samples);
  w.u<int32_t>(s_.direct_samples);
  w.f(s_.pixel_floor);
  w.f(s_.adaptive_threshold);
  w.u<uint64_t>(s_.seed);
  w.box(index_.world());
  w.u<uint64_t>(records_.size());
  for (size_t i = 0; i < records_.size(); ++i) {
    const WardRecord& R = records_[i];
    w.vec(R.p);
    w.vec(R.n);
    w.spectrum(R.E);
    for (const Spectrum& g : R.gt) w.spectrum(g);
    for (const Spectrum& g : R.gr) w.spectrum(g);
    w.f(R.R);
    w.f(R.R0);
    w.f(R.rmin_hit);
    w.u<uint32_t>(R.id);
    w.box(boxes_[i]);
  }
}

std::unique_ptr<WardCache> WardCache::deserialize(RecordReader& r) {
  const uint32_t version = r.u<uint32_t>();
  if (version != kWardPayloadVersion)
    r.fail("Ward record layout " + std::to_string(version) + " (this build reads " +
           std::to_string(kWardPayloadVersion) + ")");
  auto c = std::make_unique<WardCache>();
  WardSettings& s = c->s_;
  const uint8_t variant = r.u<uint8_t>();
  if (variant > 1) r.fail("unknown Ward variant");
  s.variant = variant ? WardVariant::HMDIC : WardVariant::MDIC;
  s.a = r.f();
  s.rmin = r.f();
  s.rmax = r.f();
  s.samples = int(r.u<int32_t>());
  s.direct_samples = int(r.u<int32_t>());
  s.pixel_floor = r.f();
  s.adaptive_threshold = r.f();
  s.seed = r.u<uint64_t>();
  if (!(s.a > 0) || !std::isfinite(s.a) || !(s.rmin > 0) || !(s.rmax >= s.rmin) || !std::isfinite(s.rmax) ||
      s.samples < 1 || s.direct_samples < 1)
    r.fail("Ward settings out of range");
  const Bounds3 world = r.box();
  if (!isFinite(world.lo) || !isFinite(world.hi) || world.empty()) r.fail("Ward index bounds not finite");
  c->index_.reset(world);
  c->zone_index_.reset(world);
  const uint64_t n = r.count(kWardRecordBytes);
  c->records_.reserve(n);
  c->boxes_.reserve(n);
  for (uint64_t i = 0; i < n; ++i) {
    WardRecord R;
    R.p = r.vec();
    R.n = r.vec();
    R.E = r.spectrum();
    for (Spectrum& g : R.gt) g = r.spectrum();
    for (Spectrum& g : R.gr) g = r.spectrum();
    R.R = r.f();
    R.R0 = r.f();
    R.rmin_hit = r.f();
    R.id = r.u<uint32_t>();
    const Bounds3 b = r.box();
    if (R.id != i) r.fail("Ward record " + std::to_string(i) + " has id " + std::to_string(R.id));
    if (!R.isFinite() || !isFinite(R.n) || !std::isfinite(R.R0) || !isFinite(b.lo) || !isFinite(b.hi))
      r.fail("Ward record " + std::to_string(i) + " is not finite");
    c->boxes_.push_back(b);
    c->insertIntoIndexes(R, b);
    c->records_.push_back(std::move(R));
  }
  if (!r.atEnd()) r.fail("trailing bytes after the last Ward record");
  return c;
}

}  // namespace smokevis
