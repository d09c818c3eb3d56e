#pragma once
// The classic irradiance caches ARIC is compared with (METHOD.md 1): Ward records caching
// *indirect* irradiance only, direct light recomputed per pixel at render time.
//   MDIC  radius = minimum hit distance (Tabellion & Lamorlette 2004), Ward-Heckbert gradients.
//   HMDIC radius = harmonic mean of hit distances (Ward 1988) limited by E/|grad_t E|, neighbour
//         clamping and adaptive caching (Krivanek et al. 2006).
// Weight (Ward 1988): w(p) = 1 / (|p - x_R| / R + sqrt(1 - n_p . n_R)), records with w > 1/a;
// E(p) = sum w E_R(p) / sum w, E_R(p) = E_R + (n_R x n_p) . grad_r + (p - x_R) . grad_t (>= 0).
// Gradients (Ward & Heckbert 1992; translational form of Krivanek et al. 2005, as Mitsuba 0.6;
// research/literature.md 1.4), over the M x N stratified hemisphere of cache/record_sampling.h:
//   grad_r = n_R x g,  g = pi/(MN) sum L_jk tan(theta_j) u(phi_jk)   (tilt derivative, re-derived)
//   grad_t = sum_k sum_{j>=1} u_k 2 pi cos^2(th_j-) sin(th_j-) / (N min(r_jk, r_j-1,k)) (L_jk - L_j-1,k)
//          + sum_k sum_j v_k- cos(th_j)(cos th_j- - cos th_j+) / (sin(th_j) min(r_jk, r_j,k-1)) (L_jk - L_j,k-1)
// Same sampler, sample counts, index and fill loop as ARIC.
#include <memory>
#include <vector>

#include "cache/cache_common.h"
#include "cache/fill_loop.h"
#include "cache/record_index.h"

namespace smokevis {

class RecordWriter;
class RecordReader;

struct WardRecord {
  Vec3 p, n;
  Spectrum E;           // indirect irradiance
  Spectrum gt[3];       // translational gradient (world x, y, z components)
  Spectrum gr[3];       // rotational gradient
  float R = 0;          // radius in use (after clamping)
  float R0 = 0;         // radius before neighbour clamping
  float rmin_hit = 0;   // smallest hit distance
  uint32_t id = 0;
  bool isFinite() const;
};

enum class WardVariant { MDIC, HMDIC };

struct WardSettings {
  WardVariant variant = WardVariant::MDIC;
  float a = 0.2f;                 // Ward's accuracy
  float rmin = 0.01f, rmax = 0.2f;
  int samples = 256;
  int direct_samples = 16;        // light samples per pixel at render (spread over the spp)
  float pixel_floor = 1.5f;
  float adaptive_threshold = 0.1f;  // HMDIC adaptive caching: relative disagreement that halves R
  uint64_t seed = 0;
};

class WardCache {
 public:
  WardCache() = default;
  WardCache(const Scene& scene, const WardSettings& s);
  const WardSettings& settings() const { return s_; }

  bool createRecord(const PathTracer& pt, const Vec3& p, const Vec3& n, uint64_t key, float r_floor, WardRecord* R,
                    uint64_t* rays) const;
  // Indirect irradiance at (p, n); `relax` scales a.
  bool lookup(const Vec3& p, const Vec3& n, Spectrum* E, float relax = 1.0f) const;
  // Inserts a record (HMDIC: adaptive caching and neighbour clamping first).
  void insert(WardRecord&& R);

  FillStats fillFromCamera(const Scene& scene, const RayTracer& tracer, const Camera& camera,
                           tbb::task_arena& arena, uint64_t* rays, const ProgressCallback& progress = {});
  // Then at the render's own sample positions (see AricCache::fillFromRenderSamples).
  FillStats fillFromRenderSamples(const Scene& scene, const RayTracer& tracer, const Camera& camera,
                                  const RenderSettings& rs, tbb::task_arena& arena, uint64_t* rays,
                                  const ProgressCallback& progress = {});
  FillStats fillAtPoints(const Scene& scene, const RayTracer& tracer, const std::vector<Vec3>& p,
                         const std::vector<Vec3>& n, tbb::task_arena& arena, uint64_t* rays);
  Image render(const Scene& scene, const RayTracer& tracer, const Camera& camera, const RenderSettings& rs,
               tbb::task_arena& arena, CacheRenderStats* st, const ProgressCallback& progress = {}) const;
  void writeRecordsPng(const Image& image, const Camera& camera, const RayTracer& tracer,
                       const std::string& path) const;

  const std::vector<WardRecord>& records() const { return records_; }
  size_t memoryBytes() const {
    return records_.capacity() * (sizeof(WardRecord) + sizeof(Bounds3)) + index_.memoryBytes() +
           zone_index_.memoryBytes();
  }

  // Snapshot payload (cache/record_codec.h): settings, index world, every record with the index box
  // it was inserted with (HMDIC clamping shrinks radii later, the box stays), bit-exact; restoring
  // re-indexes without re-running adaptive caching or clamping. Throws InputError when inconsistent.
  void serialize(RecordWriter& w) const;
  static std::unique_ptr<WardCache> deserialize(RecordReader& r);

 private:
  // Ward's weight of r at (p, n) for accuracy a (false where r does not contribute), and
  // acc += w E_R(p) (clamped >= 0 per band).
  bool weight(const WardRecord& r, const Vec3& p, const Vec3& n, float a, float* w) const;
  void accumulate(const WardRecord& r, const Vec3& p, const Vec3& n, float w, Spectrum* acc) const;
  void insertIntoIndexes(const WardRecord& R, const Bounds3& box);
  Bounds3 boundsOf(const WardRecord& r) const;
  float pixelFloor(const Camera& camera, float dist) const;
  WardSettings s_;
  std::vector<WardRecord> records_;
  std::vector<Bounds3> boxes_;  // index box of each record (as inserted)
  RecordIndex index_;           // boxes of the relaxed influence kRelax a R (as inserted)
  RecordIndex zone_index_;      // boxes of the influence a R at insertion, for lookups at relax 1
};

}  // namespace smokevis
