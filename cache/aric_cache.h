#pragma once
// ARIC: the adaptive-record surface irradiance cache (METHOD.md 2; docs/method.md "ARIC").
//
// Record creation at (x_R, n_R): hemisphere paths + light samples (cache/record_sampling.h) ->
// E(R) = E_direct + E_indirect and equivalent sources (cache/equivalent_sources.h); 8 axis
// lengths from the nearest geometry (a ray along each axis, and the hit distances of hemisphere
// samples projecting into the axis' pi/4 sector), clamped to [r_floor, r_max]; per axis the
// translational model fitted to the equivalent sources *with* visibility and cut by the rho test
// (cache/taylor_fit.h); per axis the rotational model fitted to the sources with the normal tilted
// towards the axis, over [0, alpha_max].
// Fill: coarse-to-fine passes over the image's primary hits (cache/fill_loop.h), deterministic.
// Render: interpolation only; records hold direct + indirect, so no shadow ray is cast.
#include <memory>
#include <vector>

#include "cache/aric_record.h"
#include "cache/cache_common.h"
#include "cache/fill_loop.h"
#include "cache/record_index.h"

namespace smokevis {

class RecordWriter;
class RecordReader;

struct AricSettings {
  float rho = 0.1f;
  float alpha_max = 20.0f * kPi / 180.0f;
  float rmin = 0.01f, rmax = 0.2f;  // zone clamp (m)
  int samples = 256;                // hemisphere samples per record
  int direct_samples = 64;          // area-light samples per record
  int rho_samples = 8;              // rho-test points per axis
  // Indirect sources whose visibility the fits and the rho test re-test at P (the k largest at x_R).
  // [choice] docs/method.md "Visibility of indirect sources": 0 (was 16) — testing removes the
  // sources P cannot see but cannot add the surfaces P sees and x_R did not, a one-sided error of
  // first order in |RP| (Cornell box: -1.8 % at half an axis); untested, the two cancel to first
  // order. Direct sources (hard shadows) are always re-tested.
  int vis_indirect = 0;
  float pixel_floor = 1.5f;         // r_floor = max(rmin, pixel_floor pixel footprints) when filling from a camera
  uint64_t seed = 0;
  float time = 0.0f;                // simulation time of the smoke (scenes with media: record paths see it)
};

struct AricCreateStats {
  uint64_t rays = 0, nonfinite = 0, axes_cut = 0;
};

class AricCache {
 public:
  AricCache() = default;
  AricCache(const Scene& scene, const AricSettings& s);
  const AricSettings& settings() const { return s_; }

  // Builds one record at (p, n); stream_key makes its samples deterministic. false (and a
  // nonfinite count) if the record is not finite. value_only: E and E_stderr_lux only
  // (bit-identical to the full record's), no axis lengths, rho test or gradients (lengths r_floor
  // or rmin, gradients 0): what the spatio-temporal photometric test compares. Never inserted.
  bool createRecord(const Scene& scene, const PathTracer& pt, const Vec3& p, const Vec3& n, uint64_t stream_key,
                    float r_floor, AricRecord* R, AricCreateStats* st, bool value_only = false) const;

  // Interpolated irradiance at (p, n); false if no record covers the point.
  bool lookup(const Vec3& p, const Vec3& n, Spectrum* E, float* weight_sum = nullptr) const;
  // The render's second try for a point no zone covers: zones grown x1.5 (false if still none).
  bool lookupRelaxed(const Vec3& p, const Vec3& n, Spectrum* E) const;
  bool covered(const Vec3& p, const Vec3& n) const;

  void insert(AricRecord&& R);

  // Fill from the primary hits of a camera (pixel centres, coarse to fine).
  FillStats fillFromCamera(const Scene& scene, const RayTracer& tracer, const Camera& camera,
                           tbb::task_arena& arena, AricCreateStats* st, const ProgressCallback& progress = {});
  // Then fill at the render's own (jittered) sample positions for settings `rs` (same rays as
  // render()), so that render() finds a record for every point it shades.
  FillStats fillFromRenderSamples(const Scene& scene, const RayTracer& tracer, const Camera& camera,
                                  const RenderSettings& rs, tbb::task_arena& arena, AricCreateStats* st,
                                  const ProgressCallback& progress = {});
  // Fill at given points (sensors), in order.
  FillStats fillAtPoints(const Scene& scene, const RayTracer& tracer, const std::vector<Vec3>& p,
                         const std::vector<Vec3>& n, tbb::task_arena& arena, AricCreateStats* st);

  Image render(const Scene& scene, const RayTracer& tracer, const Camera& camera, const RenderSettings& rs,
               tbb::task_arena& arena, CacheRenderStats* st, const ProgressCallback& progress = {}) const;

  // The image with record positions (dots) and zone outlines drawn over it.
  void writeRecordsPng(const Image& image, const Camera& camera, const RayTracer& tracer,
                       const std::string& path) const;

  const std::vector<AricRecord>& records() const { return records_; }
  size_t memoryBytes() const {
    return records_.capacity() * sizeof(AricRecord) + index_.memoryBytes() + zone_index_.memoryBytes();
  }
  // Index over the zones grown x1.5 (what the relaxed second try needs); zoneIndex() over the zones
  // as stored (AricRecord::zoneBounds), for lookups and coverage tests at zone_scale 1. Both visit
  // a point's records in the same (id) order, so either gives the same sums.
  const RecordIndex& index() const { return index_; }
  const RecordIndex& zoneIndex() const { return zone_index_; }

  // Snapshot payload (cache/record_codec.h): settings, index world and every record, bit-exact;
  // a restored cache renders the same image as the original (same records, same index built in
  // the same order). deserialize() throws InputError on anything inconsistent.
  void serialize(RecordWriter& w) const;
  static std::unique_ptr<AricCache> deserialize(RecordReader& r);

 private:
  // sum_R w_R E_R(P) / sum_R w_R over the records the index finds at q.p.
  bool interpolate(const AricQuery& q, Spectrum* E, float* weight_sum) const;
  AricSettings s_;
  AricLookupParams lp_;
  std::vector<AricRecord> records_;
  RecordIndex index_, zone_index_;
};

}  // namespace smokevis
