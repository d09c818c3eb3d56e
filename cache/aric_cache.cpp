#include "cache/aric_cache.h"

#include <algorithm>
#include <cmath>

#include "cache/equivalent_sources.h"
#include "cache/record_codec.h"
#include "cache/record_sampling.h"
#include "cache/taylor_fit.h"

namespace smokevis {

namespace {
constexpr float kIndexScale = 1.5f;  // index boxes cover the relaxed zones of the render's second try

Bounds3 worldFor(const Scene& scene, float rmax) {
  Bounds3 b = scene.bounds();
  if (b.empty()) {
    b.expand({-1, -1, -1});
    b.expand({1, 1, 1});
  }
  const float m = kIndexScale * rmax * 1.1f + 1e-3f;
  b.lo = b.lo - Vec3{m, m, m};
  b.hi = b.hi + Vec3{m, m, m};
  return b;
}
}  // namespace

AricCache::AricCache(const Scene& scene, const AricSettings& s) : s_(s) {
  lp_.alpha_max = s.alpha_max;
  index_.reset(worldFor(scene, s.rmax));
  zone_index_.reset(index_.world());
}

bool AricCache::createRecord(const Scene& scene, const PathTracer& pt, const Vec3& p, const Vec3& n,
                             uint64_t stream_key, float r_floor, AricRecord* R, AricCreateStats* st,
                             bool value_only) const {
  const RayTracer& tracer = pt.tracer();
  const Frame f = Frame::fromZ(n);
  R->p = p;
  R->n = n;
  R->u = f.x;
  R->v = f.y;

  // 1. Monte Carlo samples -> E(R) and equivalent sources.
  HemisphereGather g;
  gatherHemisphere(pt, p, f, s_.samples, s_.seed, recordStream(stream_key, 0), &g);
  st->rays += g.rays;
  st->nonfinite += g.nonfinite;
  EquivalentSources eq(&scene, &tracer);
  const float cells = float(g.s.size());
  for (const HemisphereSample& h : g.s) {
    EquivalentSource e;
    if (hemisphereSource(h, cells, &e)) eq.add(e);
  }
  double var_dir = 0;
  uint64_t rays = 0;
  const Spectrum Ed = gatherDirect(pt, scene, p, n, s_.direct_samples, s_.seed, recordStream(stream_key, 1), &eq,
                                   &var_dir, &rays);
  R->E = g.E + Ed;
  if (pt.hasMedia()) eq.setSmoke(&scene.media, pt.time(), offsetRayOrigin(p, n));
  R->E_stderr_lux = float(std::sqrt(g.var_lux + var_dir));
  auto finish = [&] {
    st->rays += rays;
    if (!R->isFinite()) {
      ++st->nonfinite;
      return false;
    }
    return true;
  };
  if (value_only) {  // E only: no zone, no gradients (see the header)
    const float l = r_floor > 0 ? r_floor : s_.rmin;
    for (int k = 0; k < kAricAxes; ++k) {
      R->len[k] = l;
      R->G1[k] = R->G2[k] = R->Grot1[k] = R->Grot2[k] = Spectrum(0.0f);
    }
    return finish();
  }

  // 2. Axis lengths from the nearest geometry.
  float len[kAricAxes];
  const Vec3 o = offsetRayOrigin(p, n);
  for (int k = 0; k < kAricAxes; ++k) {
    len[k] = s_.rmax;
    SurfaceHit hit;
    ++rays;
    if (tracer.intersect(Ray{o, R->axis(k), s_.rmax}, &hit)) len[k] = std::min(len[k], hit.t);
  }
  for (const HemisphereSample& h : g.s) {
    if (!std::isfinite(h.dist)) continue;
    const float x = dot(h.wi, R->u), y = dot(h.wi, R->v);
    if (x * x + y * y < 1e-8f) continue;
    float th = std::atan2(y, x);
    if (th < 0) th += 2.0f * kPi;
    const int k = int(std::lround(th / kAricBeta)) % kAricAxes;  // sector centred on axis k
    len[k] = std::min(len[k], h.dist);
  }
  // At most kAxisHarmonicCap x the harmonic mean R of the samples' hit distances ([choice]
  // docs/method.md "Axis lengths"): the equivalent sources' re-estimate, which the fits and the
  // rho test use, drifts low as P nears the surfaces around the record, sampled sparsely from x_R.
  const float cap = kAxisHarmonicCap * harmonicMeanDistance(g, /*hits_only=*/true);
  for (float& l : len) l = std::min(std::max(std::min(l, cap), r_floor), s_.rmax);

  // 3. Translational models with the rho test (visibility re-tested along the axis).
  const std::vector<uint8_t> mask = eq.importantIndirect(p, n, s_.vis_indirect);
  RhoTestParams rp;
  rp.rho = s_.rho;
  rp.samples = s_.rho_samples;
  rp.min_length = r_floor;
  for (int k = 0; k < kAricAxes; ++k) {
    const Vec3 a = R->axis(k);
    const TaylorFit fit = fitAxisWithRhoTest(R->E, len[k], rp, [&](float D) {
      return eq.evaluateVisible(p + a * D, n, &mask, &rays);
    });
    R->len[k] = fit.length;
    R->G1[k] = fit.G1;
    R->G2[k] = fit.G2;
    st->axes_cut += fit.cut ? 1 : 0;
  }
  // 3b. [choice] The rho test between axes too: on each sector's bisector, the interpolated model
  // (tau blend of the two axes) against the equivalent sources; where it fails, both axes of the
  // sector are shortened to the last good point (their fits stay valid on a shorter range).
  for (int round = 0; round < 3; ++round) {
    bool changed = false;
    for (int k = 0; k < kAricAxes; ++k) {
      const int k2 = (k + 1) % kAricAxes;
      const float th = (float(k) + 0.5f) * kAricBeta;
      const Vec3 dir = R->u * std::cos(th) + R->v * std::sin(th);
      const float rpp = zoneRadius(R->len, th);
      const int M = s_.rho_samples;
      float good = 0;
      bool fail = false;
      for (int j = 1; j <= M; ++j) {
        const float D = rpp * float(j) / float(M);
        const Vec3 q = p + dir * D;
        const double ye = photometric(eq.evaluateVisible(q, n, &mask, &rays));
        const double ym = photometric(aricExtrapolate(*R, q, n));
        if (std::fabs(ym - ye) > s_.rho * std::max(ye, 1e-6 * photometric(R->E) + 1e-30)) {
          fail = true;
          break;
        }
        good = D;
      }
      if (!fail) continue;
      const float scale = std::max(good, r_floor) / rpp;
      if (scale >= 1.0f) continue;
      R->len[k] = std::max(R->len[k] * scale, r_floor);
      R->len[k2] = std::max(R->len[k2] * scale, r_floor);
      changed = true;
    }
    if (!changed) break;
  }

  // 4. Rotational models: the normal tilted towards each axis, same point (visibility unchanged).
  RhoTestParams rr;
  rr.rho = 0;
  rr.samples = 4;
  for (int k = 0; k < kAricAxes; ++k) {
    const Vec3 a = R->axis(k);
    const TaylorFit fit = fitAxisWithRhoTest(R->E, s_.alpha_max, rr, [&](float al) {
      return eq.evaluate(p, n * std::cos(al) + a * std::sin(al));
    });
    R->Grot1[k] = fit.G1;
    R->Grot2[k] = fit.G2;
  }
  return finish();
}

bool AricCache::interpolate(const AricQuery& q, Spectrum* E, float* weight_sum) const {
  float wsum = 0;
  Spectrum acc(0.0f);
  const RecordIndex& index = q.lp.zone_scale <= 1.0f ? zone_index_ : index_;
  index.forEachContaining(q.p, [&](uint32_t id) {
    const AricRecord& R = records_[id];
    AricHit hit;
    if (!aricWeight(R, q, &hit)) return;
    wsum += hit.w;
    aricAccumulate(R, q, hit, &acc);
  });
  if (weight_sum) *weight_sum = wsum;
  if (!(wsum > 0)) return false;
  *E = acc / wsum;
  return true;
}

bool AricCache::lookup(const Vec3& p, const Vec3& n, Spectrum* E, float* weight_sum) const {
  return interpolate(AricQuery(p, n, lp_), E, weight_sum);
}

bool AricCache::lookupRelaxed(const Vec3& p, const Vec3& n, Spectrum* E) const {
  AricLookupParams relaxed = lp_;
  relaxed.zone_scale = kIndexScale;
  return interpolate(AricQuery(p, n, relaxed), E, nullptr);
}

bool AricCache::covered(const Vec3& p, const Vec3& n) const {
  // The zone + normal + front tests, without evaluating the models; stops at the first record.
  const AricQuery q(p, n, lp_);
  return zone_index_.anyContaining(p, [&](uint32_t id) {
    AricHit hit;
    return aricInZone(records_[id], q, &hit);
  });
}

void AricCache::insert(AricRecord&& R) {
  R.id = uint32_t(records_.size());
  // Both indexes visit a point's records in id order (cache/record_index.h).
  zone_index_.insert(R.id, R.zoneBounds());
  index_.insert(R.id, R.bounds(kIndexScale));
  records_.push_back(std::move(R));
}

namespace {
// The fill over any candidate source (pixel centres, render samples, sensors).
template <class Key, class CandFn>
FillStats aricFill(AricCache& cache, const Scene& scene, const PathTracer& pt, const std::vector<std::vector<Key>>& batches,
                   CandFn&& candidate, tbb::task_arena& arena, AricCreateStats* st, const ProgressCallback& progress) {
  std::atomic<uint64_t> rays{0}, nonfinite{0}, cut{0};
  auto covered = [&](const FillCandidate& c) { return cache.covered(c.p, c.n); };
  auto make = [&](const FillCandidate& c, AricRecord* R) {
    AricCreateStats s;
    const bool ok = cache.createRecord(scene, pt, c.p, c.n, c.key, c.floor, R, &s);
    rays += s.rays + c.rays;
    nonfinite += s.nonfinite;
    cut += s.axes_cut;
    return ok;
  };
  auto ins = [&](AricRecord&& R) { cache.insert(std::move(R)); };
  const FillStats fs = fillAtCandidates<AricRecord>(batches, candidate, covered, make, ins, &rays, &arena, progress);
  st->rays += rays;
  st->nonfinite += nonfinite;
  st->axes_cut += cut;
  return fs;
}
}  // namespace

FillStats AricCache::fillFromCamera(const Scene& scene, const RayTracer& tracer, const Camera& camera,
                                    tbb::task_arena& arena, AricCreateStats* st, const ProgressCallback& progress) {
  const PathTracer pt(scene, tracer, s_.time);
  auto floor = [&](float dist) {
    return std::min(std::max(s_.rmin, s_.pixel_floor * pixelFootprint(camera, dist)), s_.rmax);
  };
  return aricFill(*this, scene, pt, coarseToFineBatches(camera.width, camera.height),
                  pixelCentreCandidates(tracer, camera, floor), arena, st, progress);
}

FillStats AricCache::fillFromRenderSamples(const Scene& scene, const RayTracer& tracer, const Camera& camera,
                                           const RenderSettings& rs, tbb::task_arena& arena, AricCreateStats* st,
                                           const ProgressCallback& progress) {
  const PathTracer pt(scene, tracer, s_.time);
  auto floor = [&](float dist) {
    return std::min(std::max(s_.rmin, s_.pixel_floor * pixelFootprint(camera, dist)), s_.rmax);
  };
  return aricFill(*this, scene, pt, renderSampleBatches(tracer, camera, rs, arena),
                  renderSampleCandidates(tracer, camera, rs, floor), arena, st, progress);
}

FillStats AricCache::fillAtPoints(const Scene& scene, const RayTracer& tracer, const std::vector<Vec3>& p,
                                  const std::vector<Vec3>& n, tbb::task_arena& arena, AricCreateStats* st) {
  const PathTracer pt(scene, tracer, s_.time);
  std::vector<std::vector<uint32_t>> batches(1);
  for (uint32_t i = 0; i < p.size(); ++i) batches[0].push_back(i);
  return aricFill(*this, scene, pt, batches, pointCandidates(p, n, s_.rmin), arena, st, {});
}

Image AricCache::render(const Scene& scene, const RayTracer& tracer, const Camera& camera, const RenderSettings& rs,
                        tbb::task_arena& arena, CacheRenderStats* st, const ProgressCallback& progress) const {
  auto E = [&](const PrimaryHit& h, Sampler&, uint64_t*, Spectrum* e) { return lookup(h.hit.p, h.n, e); };
  auto fallback = [&](const PrimaryHit& h, Sampler&, uint64_t*, Spectrum* e) { return lookupRelaxed(h.hit.p, h.n, e); };
  return renderFromIrradiance(scene, tracer, camera, rs, arena, E, fallback, st, progress);
}

void AricCache::writeRecordsPng(const Image& image, const Camera& camera, const RayTracer& tracer,
                                const std::string& path) const {
  std::vector<unsigned char> rgb = tonemapRgb8(image);
  const int W = image.width, H = image.height;
  const unsigned char zone[3] = {40, 200, 255}, dot_c[3] = {255, 40, 40};
  for (const AricRecord& R : records_) {
    float cx, cy;
    if (!projectToPixel(camera, R.p, &cx, &cy)) continue;
    if (!tracer.visible(camera.position, offsetRayOrigin(R.p, R.n))) continue;
    constexpr int kSeg = 32;
    float px0 = 0, py0 = 0;
    bool have = false;
    for (int i = 0; i <= kSeg; ++i) {
      const float th = 2.0f * kPi * float(i % kSeg) / kSeg;
      const float r = zoneRadius(R.len, th);
      const Vec3 q = R.p + (R.u * std::cos(th) + R.v * std::sin(th)) * r;
      float px, py;
      const bool ok = projectToPixel(camera, q, &px, &py);
      if (ok && have) drawLine(rgb, W, H, px0, py0, px, py, zone);
      px0 = px;
      py0 = py;
      have = ok;
    }
    drawDot(rgb, W, H, cx, cy, 1, dot_c);
  }
  writePngRgb8(rgb, W, H, path);
}

// Payload layout (little endian): u32 layout version 1; settings (incl. the smoke time); index world box; u64 count; per
// record p, n, u, v, len[8], E, G1[8], G2[8], Grot1[8], Grot2[8], E_stderr_lux, id.
namespace {
constexpr uint32_t kAricPayloadVersion = 1;
}  // namespace

void AricCache::serialize(RecordWriter& w) const {
  w.u<uint32_t>(kAricPayloadVersion);
  w.f(s_.rho);
  w.f(s_.alpha_max);
  w.f(s_.rmin);
  w.f(s_.rmax);
  w.u<int32_t>(s_.samples);
  w.u<int32_t>(s_.direct_samples);
  w.u<int32_t>(s_.rho_samples);
  w.u<int32_t>(s_.vis_indirect);
  w.f(s_.pixel_floor);
  w.u<uint64_t>(s_.seed);
  w.f(s_.time);
  w.box(index_.world());
  w.u<uint64_t>(records_.size());
  for (const AricRecord& R : records_) fields(w, R);  // cache/record_codec.h
}

std::unique_ptr<AricCache> AricCache::deserialize(RecordReader& r) {
  const uint32_t version = r.u<uint32_t>();
  if (version != kAricPayloadVersion)
    r.fail("ARIC record layout " + std::to_string(version) + " (this build reads " +
           std::to_string(kAricPayloadVersion) + ")");
  auto c = std::make_unique<AricCache>();
  AricSettings& s = c->s_;
  s.rho = r.f();
  s.alpha_max = r.f();
  s.rmin = r.f();
  s.rmax = r.f();
  s.samples = int(r.u<int32_t>());
  s.direct_samples = int(r.u<int32_t>());
  s.rho_samples = int(r.u<int32_t>());
  s.vis_indirect = int(r.u<int32_t>());
  s.pixel_floor = r.f();
  s.seed = r.u<uint64_t>();
  s.time = r.f();
  if (!(s.rho > 0) || !(s.alpha_max > 0 && s.alpha_max < kPi) || !(s.rmin > 0) || !(s.rmax >= s.rmin) ||
      !std::isfinite(s.rmax) || s.samples < 1 || s.rho_samples < 1 || !std::isfinite(s.time))
    r.fail("ARIC settings out of range");
  c->lp_.alpha_max = s.alpha_max;
  const Bounds3 world = r.box();
  if (!isFinite(world.lo) || !isFinite(world.hi) || world.empty()) r.fail("ARIC index bounds not finite");
  c->index_.reset(world);
  c->zone_index_.reset(world);
  const uint64_t n = r.count(kAricRecordBytes);
  c->records_.reserve(n);
  for (uint64_t i = 0; i < n; ++i) {
    AricRecord R;
    fields(r, R);  // cache/record_codec.h
    if (R.id != i) r.fail("ARIC record " + std::to_string(i) + " has id " + std::to_string(R.id));
    if (!R.isFinite()) r.fail("ARIC record " + std::to_string(i) + " is not finite");
    c->insert(std::move(R));  // same boxes, same order: the same octree as the original
  }
  if (!r.atEnd()) r.fail("trailing bytes after the last ARIC record");
  return c;
}

}  // namespace smokevis
