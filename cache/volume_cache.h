#pragma once
// Volume ARIC cache (METHOD.md section 3; docs/method.md "Volume ARIC"): adaptive volume records
// (cache/volume_record.h) placed along camera rays under the coverage tolerance chi, and rendering
// that integrates tau sigma_s phi/(4 pi) along each camera ray from the records (no light paths for
// the medium) plus tau x the surface term.
//
// Record value (fluence phi at x_R), from path-traced samples with three kinds of equivalent point
// sources:
//  * Direct: `direct_samples` light samples (core/light_sampler.h, no receiver cosine at a volume
//    point); a point/spot light is the light itself (intensity re-evaluated towards P), an area
//    sample a Lambertian emitter point, a directional light a plane wave. Area lights are also
//    reached by the sphere directions below (emitters close to x_R, e.g. a luminous wall, are
//    hopeless by area sampling alone: 1/d^2 variance); the two estimators are combined with the
//    multi-sample balance heuristic, w = n_a p_a / (M p_light + N / 4pi), each hit or sample a
//    Direct (Lambertian) source with its weight frozen.
//  * SurfaceIndirect / VolumeIndirect: `record_samples` stratified directions over the sphere
//    (pdf 1/4pi), each traced by the volumetric path tracer below WITHOUT emission seen directly
//    (that is the direct part); the first event of the path (a surface hit, or a scattering event in
//    the medium found by spectral tracking) becomes an isotropic source of intensity
//    I = (4pi/N) L d^2 / tau(x_R, x_i), so that at x_R it reproduces the estimator exactly and at P
//    it is attenuated by tau(x_i, P); volume-indirect sources within h of P (the spacing of the
//    scattering events there, <= |P - x_R|, <= 1/sigma_t(P)) count as a uniform ball of radius h.
// V_Tr = V tau at P: V by a shadow ray for the direct sources ([choice] frozen visibility for the
// indirect ones, as the surface ARIC's unimportant sources), tau = exp(-opticalDepth) (deterministic).
//
// Placement (METHOD 3.4), per camera ray through a pixel centre (coarse-to-fine strides): the medium
// segment is cut into `fill_steps` steps with weights c_j = tau(x_e, x_j) sigma_s(x_j) dt x I_j,
// I_j the interpolated fluence where records cover x_j and a cheap probe (`probe_samples`
// visibility-tested, attenuated light samples; floored by the records' mean fluence) where none does; if the uncovered share
// sum_uncovered c_j / sum c_j >= chi, a record is added at the step of largest c_j of the most
// important uncovered interval, and the ray is examined again. Segments whose sum of
// tau sigma_s dt is negligible (empty, black or fully occluded medium) are skipped.
// Determinism: rounds over a batch of rays: (parallel) each ray proposes at most one position from
// the cache as it stands, (parallel) records are computed, (sequential, ray order) a record is kept
// unless a record kept earlier in the same round already covers its position. Same numbers for any
// thread count.
#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>

#include <tbb/task_arena.h>

#include "cache/record_index.h"
#include "cache/volume_record.h"
#include "cache/volume_zone.h"
#include "core/camera.h"
#include "core/film.h"
#include "core/geometry.h"
#include "core/integrator.h"
#include "core/light_sampler.h"
#include "core/media.h"
#include "core/scene.h"

namespace smokevis {

struct VolumeCacheParams {
  float chi = 0.05f;              // uncovered share of the estimated in-scattered radiance allowed
  float rho = 0.1f;               // illumination test of the axis fit
  // Medium test of the axis fit (volume_record.h); 0: off (docs/method.md "Axis lengths": kept on,
  // measured both ways).
  float medium_variation = 0.5f;
  float rmin = -1, rmax = -1;     // axis length clamp (m); < 0: 0.005 / 0.32 x the scene extent
  int record_samples = 128;       // sphere directions per record (indirect sources)
  int direct_samples = 32;        // light samples per record (direct sources)
  int fit_samples = 6;            // evaluations per axis and pass
  int fill_stride = 2;            // finest pixel stride of the fill rays
  int fill_steps = 64;            // discretisation of a fill ray's medium segment
  int probe_samples = 2;          // light samples of the incident-radiance probe
  int max_rounds = 24;            // placement rounds per batch (records a ray can add)
  float render_step = -1;         // ray-marching step when rendering (m); < 0: from the media (volume_cache.cpp)
  float sphere_a = 0.2f;          // spherical zones: radius a R (Ward's accuracy a; R below), as MDIC/HMDIC
  using Zone = VolumeZone;         // cache/volume_zone.h: adaptive (default) or a spherical baseline
  Zone zone = Zone::Adaptive;
  // Volume-indirect sources (scattering events) in the gradients. true (default) = the slide's
  // model (all three kinds; those near P re-estimated as a uniform ball, docs/method.md "near
  // field"): white furnace -0.8%, chi test's room 4.7% relRMSE at chi 3%. false: their fluence is
  // held at its value at x_R (furnace -1.2%, chi room 6.3%).
  bool volume_source_gradients = true;
  float time = 0;
  uint64_t seed = 0;
};

struct VolumeCacheStats {
  uint64_t records = 0, computed = 0, rejected_nonfinite = 0, rays = 0, segments = 0, segments_skipped = 0;
  uint64_t render_misses = 0;   // march points no zone covered, even grown x2 (in-scattering counts as 0)
  uint64_t render_points = 0;   // march points that needed in-scattering
  uint64_t render_relaxed = 0;  // march points only a zone grown x2 covered (record fluence used)
  uint64_t render_edge_pixels = 0, render_edge_samples = 0;  // edge samples (core/tile_renderer.h)
  double fill_seconds = 0, render_seconds = 0;
  size_t memory_bytes = 0;
};

// Stopgap volumetric path tracer (until core/volpath lands): spectral tracking free flight through
// every medium; light from the medium by one equiangular single-scattering sample per segment (MIS,
// power heuristic, with the emission phase-sampled rays hit; volume_cache.cpp), NEE at surface
// vertices without MIS (emission seen from a surface vertex is not counted; emission seen directly
// by the first segment only with `first_emission`), shadow-ray transmittance deterministic
// (exp -opticalDepth: ratio tracking with roulette made the NEE of dense smoke a heavy-tailed
// 0-or-huge estimate), cosine-sampled Lambertian bounces, phase sampling, Russian roulette with no
// maximum depth. Returns the radiance arriving at ray.o along -ray.d (ray.d unit).
struct FirstEvent {
  enum Kind : uint8_t { None, Surface, Medium } kind = None;
  Vec3 p, n;       // position (and surface normal facing the ray origin)
  float t = 0;
  Spectrum Le;     // surface: emission seen there, times the path weight (tau), whatever first_emission
  uint32_t tri = 0;
  float cos_l = 0; // |cos| at the emitter
};
class VolumePathTracer {
 public:
  VolumePathTracer(const Scene& scene, const RayTracer& tracer, float time);
  // skip_first_nee: no light sample at a scattering event of the first segment (the caller
  // estimates that single scattering itself, singleScatterEquiangular in volume_cache.cpp).
  Spectrum Li(Ray ray, TrackingRng& rng, bool first_emission, FirstEvent* first, uint64_t* rays,
              bool skip_first_nee = false) const;
  const LightSampler& lights() const { return lights_; }
  const Scene& scene() const { return scene_; }
  const RayTracer& tracer() const { return tracer_; }
  float time() const { return time_; }

 private:
  const Scene& scene_;
  const RayTracer& tracer_;
  LightSampler lights_;
  float time_;
};

// Surface radiance towards the camera at a camera ray's first hit (x_s, unit normal n facing the
// camera, wo towards the camera). The volume cache multiplies it by tau(x_e, x_s).
using SurfaceTermFn = std::function<Spectrum(const SurfaceHit& hit, const Vec3& n, const Vec3& wo, TrackingRng& rng,
                                             uint64_t* rays)>;

class VolumeCache {
 public:
  VolumeCache(const Scene& scene, const RayTracer& tracer, const VolumeCacheParams& params);

  // Places records along the camera's rays (adds to the records already there).
  void fill(const Camera& camera, tbb::task_arena& arena, VolumeCacheStats* st);
  // Renders from the records. surface = null: emission + rho/pi x one path-traced irradiance
  // sample per pixel sample (the stopgap until the surface ARIC is hooked in).
  Image render(const Camera& camera, const RenderSettings& settings, tbb::task_arena& arena,
               const SurfaceTermFn& surface, VolumeCacheStats* st) const;

  // One record at x (deterministic for (seed, key)); false if it is not finite.
  // value_only: phi and phi_stderr_rel only (bit-identical to the full record's), no equivalent
  // sources, axis fits or zone (lengths rmin, gradients 0): what the spatio-temporal photometric
  // test compares (cache/temporal_record.h), at a fraction of the cost (the fits' optical-depth
  // marches are ~90 % of a record). Such a record is never to be inserted.
  bool computeRecord(const Vec3& x, uint64_t key, VolumeRecord* out, uint64_t* rays, bool value_only = false) const;
  // Interpolated fluence at p from the records (false if no zone covers p).
  bool fluence(const Vec3& p, Spectrum* phi) const;
  void insert(VolumeRecord r, uint64_t key = 0);
  const std::vector<VolumeRecord>& records() const { return records_; }
  // The evaluation fill() computes its records with (default: computeRecord at params.time, the
  // streams of `key`). The spatio-temporal cache evaluates its R_start there, so that the fill's
  // evaluation is the record's instead of one more. Deterministic in (x, key) as computeRecord.
  using RecordMaker = std::function<bool(const Vec3& x, uint64_t key, VolumeRecord* out, uint64_t* rays)>;
  void setRecordMaker(RecordMaker m) { maker_ = std::move(m); }
  // The stream key record i was computed with by fill() (insert()'s key; 0 by default).
  uint64_t recordKey(size_t i) const { return keys_[i]; }
  const VolumeCacheParams& params() const { return params_; }
  // sigma_s and sigma_t of all media at p.
  void coefficients(const Vec3& p, Spectrum* sigma_s, Spectrum* sigma_t) const;
  size_t memoryBytes() const {
    return records_.capacity() * VolumeRecord::bytes() + keys_.capacity() * sizeof(uint64_t) +
           boxes_.capacity() * sizeof(Bounds3) + reach_.capacity() * sizeof(Reach) + index_.memoryBytes();
  }

 private:
  struct Segment {
    float t0 = 0, t1 = 0;
    bool valid = false;
  };
  Segment mediumSegment(const Ray& ray, float tmax) const;
  // The buffers of a fill ray's or camera sample's lookups, one per range of fill rays / per render
  // tile: reused (cleared, capacity kept), so that propose() and the render's samples do not
  // allocate once they have grown.
  struct Scratch {
    std::vector<uint32_t> cand;  // candidates()
    std::vector<int> stack;      // RecordIndex::appendOverlapping's traversal
    std::vector<float> w, c;     // propose()'s steps
    std::vector<uint8_t> cov;
    std::vector<Vec3> pts;
  };
  // Proposes a record position on the camera ray (false: the ray is covered to chi or skipped).
  bool propose(const Ray& ray, uint64_t key, Vec3* pos, bool* skipped, uint64_t* rays, Scratch* s) const;
  Spectrum probe(const Vec3& p, TrackingRng& rng, uint64_t* rays) const;
  // The records whose (grown) zone box the ray meets on [t0, t1], sorted ids; held in s->cand.
  const std::vector<uint32_t>& candidates(const Ray& ray, float t0, float t1, Scratch* s, float grow = 1.0f) const;
  bool fluenceFrom(const std::vector<uint32_t>& cand, const Vec3& p, Spectrum* phi, bool relaxed = false,
                   bool* relaxed_used = nullptr) const;

  const Scene& scene_;
  const RayTracer& tracer_;
  VolumeCacheParams params_;
  VolumePathTracer vpt_;
  float rmin_ = 0, rmax_ = 0, extent_ = 1;
  float render_step_ = 0.005f;  // the render's march step (m), from the constructor
  std::vector<VolumeRecord> records_;
  std::vector<uint64_t> keys_;   // each record's stream key (recordKey)
  RecordMaker maker_;
  std::vector<Bounds3> boxes_;   // each record's zone box (exact)
  // Each record's x_R and (max axis length)^2, packed for the render's lookups: the zone lies
  // within that ball.
  struct Reach {
    Vec3 p;
    float r2;
  };
  std::vector<Reach> reach_;
  // Octree over the zone boxes grown x kIndexGrow around x_R (the render's relaxed second try), so
  // point and ray-segment queries do not scan every record.
  RecordIndex index_;
  double phi_lum_sum_ = 0;      // sum of Y(phi) over the records (the probe's floor)
};

}  // namespace smokevis
