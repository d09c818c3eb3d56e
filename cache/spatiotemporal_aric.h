#pragma once
// The spatio-temporal ARIC cache of a study (METHOD.md section 4; issue 8): `--method aric` on a
// study whose smoke has keyframes. Surface ARIC records and volume ARIC records become
// spatio-temporal records (cache/temporal_record.h): each lives on keyframes [T_s, T_e], holds three
// primary records R_start, R_mid, R_end evaluated with the smoke at those times, follows the
// quadratic temporal model in between (cache/temporal_aric_record.h, temporal_volume_record.h) and
// fades in over [T_{s-1}, T_s] and out over [T_e, T_{e+1}] (w_f, multiplied into its lookup weight).
//
// Two passes over the study's instants, chronological:
//  * build(instant t): the records FULLY valid at t (w_f = 1), formed at t, are put into plain
//    caches (cache/aric_cache.h, cache/volume_cache.h) and the plain fills run on the instant's view
//    (surface: pixel centres coarse to fine, then the render's samples; volume: the chi test along
//    the camera rays). Where they add a record, i.e. where no fully valid record covers the view,
//    a spatio-temporal record is created at that position with T_s = T_n (t in [T_n, T_{n+1})),
//    its lifetime adapted to visibility (shortened while the observer's camera at T_e cannot see
//    it; the camera at T is that of the study instant nearest T) and to photometry (shortened while
//    the quadratic model misses a direct evaluation at the quarter points by more than rho). Records
//    are created in the fills' deterministic order, their primary records evaluated in parallel with
//    streams keyed by their id: the same records for any thread count. The fills then run again
//    over the new records (whose zones differ a little from those of the values the fill computed)
//    until a pass creates nothing (at most 4), so building an instant again creates no record. [choice] docs/method.md: the
//    plain fills decide WHERE a record is needed (the seed's placement criteria, unchanged); the
//    surface fill's value at t is only used for that decision, the volume fill evaluates its
//    records as their R_start (T_s, the record's streams), which the temporal record keeps.
//  * render(instant t): every record alive at t (w_f > 0), formed at t (quadratic model, continued
//    into the fade zones), with weight factor w_f, and the image is rendered from records only
//    exactly as the plain volume ARIC render does (cache/volume_methods.cpp).
// Incremental (the daemon keeps this between jobs): sync() compares the scene's keyframes with the
// cache's axis; keyframes appended after the last known one extend the open records one step at a
// time (the same tests); a following build() creates records only where nothing fully valid covers
// the new views. A new camera path over known keyframes is one more build over its instants.
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>
#include <tbb/task_arena.h>

#include "cache/aric_cache.h"
#include "cache/render_methods.h"
#include "cache/temporal_aric_record.h"
#include "cache/temporal_volume_record.h"
#include "cache/volume_cache.h"

namespace smokevis {

class SpatioTemporalAric {
 public:
  // rs: the study's spp and seed (the render samples the fill covers); params: the user's.
  SpatioTemporalAric(const Scene& scene, const RayTracer& tracer, const CacheParams& params, const RenderSettings& rs,
                     LifetimeParams lifetime);

  // The keyframe times of every medium of the scene, merged.
  static TimeAxis sceneAxis(const Scene& scene);
  // Brings the axis up to the scene's keyframes (see above); false if they changed in another way
  // than appending after the last (the caller then starts a new cache). Adds
  // records_extended / records_closed / extension_evaluations to *stats.
  bool sync(const Scene& scene, tbb::task_arena& arena, nlohmann::json* stats);
  // The observer's path for the visibility test of lifetimes (replaces the previous one).
  void setPath(std::vector<StudyInstant> path) { path_ = std::move(path); }

  // Pass 1 at one instant; returns records_created (surface + volume), records_reused (records held,
  // fully valid at t, before this instant), surface/volume counts, evaluations, rays, seconds.
  nlohmann::json build(const StudyInstant& in, tbb::task_arena& arena);
  // Pass 2: the image at the instant from records only, and its statistics.
  MethodResult render(const StudyInstant& in, tbb::task_arena& arena, const ProgressCallback& progress) const;

  size_t surfaceRecords() const { return surf_.size(); }
  size_t volumeRecords() const { return vol_.size(); }
  size_t memoryBytes() const;
  const TimeAxis& axis() const { return axis_; }
  const TemporalRecord<AricRecord>& surfaceRecord(size_t i) const { return surf_[i]; }
  const TemporalRecord<VolumeRecord>& volumeRecord(size_t i) const { return vol_[i]; }

 private:
  friend struct SpatioTemporalAricCodec;  // snapshot payload (cache/cache_snapshot.cpp)
  // A primary record at t (value_only: what the photometric checks compare, see createRecord /
  // computeRecord).
  AricRecord evalSurface(const Vec3& p, const Vec3& n, float floor, uint64_t key, double t, uint64_t* rays,
                         bool value_only = false) const;
  VolumeRecord evalVolume(const Vec3& x, uint64_t key, double t, uint64_t* rays, bool value_only = false) const;
  // The lifetime's visibility test at T_e = t ([choice] docs/method.md): whether seen(camera) holds
  // for the observer at some study instant of the keyframe step ending at t, (T_{e-1}, T_e] (the
  // step the lifetime would add; the instant nearest t if the path has none there; true without a
  // path).
  template <class SeenFn>
  bool seenAtEnd(double t, SeenFn&& seen) const;
  bool surfaceVisible(const AricRecord& r, double t) const;
  bool volumeVisible(const VolumeRecord& r, double t) const;
  // The plain caches holding the records alive at t (fully valid only: for the fills).
  std::unique_ptr<AricCache> surfaceAt(double t, bool fully_valid_only) const;
  std::unique_ptr<VolumeCache> volumeAt(double t, bool fully_valid_only) const;

  const Scene& scene_;
  const RayTracer& tracer_;
  CacheParams params_;
  RenderSettings rs_;
  LifetimeParams lp_;
  double carry_ = 0;  // carried primaries' tolerance (spatiotemporal_aric.cpp MemoEval)
  AricSettings as_;
  VolumeCacheParams vp_;
  bool has_media_ = false;
  TimeAxis axis_;
  std::vector<StudyInstant> path_;
  std::vector<TemporalRecord<AricRecord>> surf_;
  std::vector<TemporalRecord<VolumeRecord>> vol_;
  // Per record: the key of its sample streams and (surface) the zone floor it was created with, so
  // that an extension evaluates it exactly as its creation did.
  struct SurfaceMeta {
    uint64_t key = 0;
    float floor = 0;
  };
  std::vector<SurfaceMeta> surf_meta_;
  std::vector<uint64_t> vol_key_;
  uint64_t next_key_ = 0;
};

}  // namespace smokevis
