#pragma once
// Participating media (smoke): homogeneous or heterogeneous (OpenVDB float grids), with keyframes in
// time, a spectral shape of extinction, spectral single-scattering albedo, isotropic or
// Henyey-Greenstein phase, and optional volume emission. The radiative transfer equation is
// METHOD.md section 0; the unbiased spectral transport (spectral tracking, ratio tracking) is in
// docs/method.md, "Media".
//
// ---------------------------------------------------------------------------------------------
// VDB CONVENTION (what the FDS import, smokevis smoke-keyframes and users must write)
//  * One openvdb::FloatGrid per keyframe file (other grids in the file are ignored), named
//      "extinction"   : extinction coefficient sigma_t at the reference wavelength, in 1/m, or
//      "soot_density" : soot mass density in kg/m^3 (sigma_t = K_m * rho, K_m = mass_extinction,
//                       default 8700 m^2/kg as FDS), or any other name the scene JSON states
//                       together with its meaning ("extinction" or "soot_density").
//    An optional "temperature" FloatGrid (K) drives blackbody volume emission.
//  * World placement is the grid's own transform (metres, the scene's world frame, y up as the
//    scene). Voxel values live at voxel CENTRES: index coordinate (i,j,k) (integer) is the centre of
//    voxel (i,j,k) and maps to world by grid.transform().indexToWorld(). So an FDS cell
//    [x0 + i dx, x0 + (i+1) dx] is written as index i with transform
//    scale(dx) then translate(x0 + dx/2, ...). Sampling is trilinear between voxel centres
//    (openvdb::tools::BoxSampler).
//  * Values must be finite and >= 0; the background (inactive value) must be 0. The medium's
//    region is the world-space box of the active voxels (grown by one voxel for the trilinear
//    support), intersected with the scene's "bounds" box if one is given.
//  * Keyframes: one file per simulation time; at time t the field is the linear blend of the two
//    enclosing keyframes, clamped to the first/last outside their range (METHOD.md 4.1).
// ---------------------------------------------------------------------------------------------
//
// Thread safety: all const member functions and the free functions below are safe to call from
// many threads at once and allocate nothing (OpenVDB is read through unsafe (unregistered)
// accessors, which is correct because grids are never modified after they are added).
// addKeyframe() must not run concurrently with lookups on the same Medium.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <openvdb/openvdb.h>

#include "core/spectrum.h"
#include "core/vecmath.h"

namespace smokevis {

class MajorantGrid;  // core/majorant_grid.h

// Small PCG32 generator for the stochastic estimators (O'Neill 2014, pcg32 XSH RR). Seed it from
// the path's sampler so results are deterministic whatever the thread count.
struct TrackingRng {
  uint64_t state = 0x853c49e6748fea9bULL, inc = 0xda3e39cb94b95bdbULL;
  TrackingRng() = default;
  explicit TrackingRng(uint64_t seed, uint64_t stream = 1) {
    inc = (stream << 1u) | 1u;
    state = 0;
    nextU32();
    state += seed;
    nextU32();
  }
  uint32_t nextU32() {
    const uint64_t old = state;
    state = old * 6364136223846793005ULL + inc;
    const uint32_t xorshifted = uint32_t(((old >> 18u) ^ old) >> 27u);
    const uint32_t rot = uint32_t(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
  }
  // Uniform in [0, 1).
  float uniform() { return float(nextU32() >> 8) * 0x1p-24f; }
};

// Medium coefficients at one point and time (all per band, SI units).
struct MediumProperties {
  Spectrum sigma_a;   // absorption, 1/m
  Spectrum sigma_s;   // scattering, 1/m
  Spectrum emission;  // volume emission radiance L_e, W m^-2 sr^-1 nm^-1 (source term is sigma_a L_e)
  Spectrum sigmaT() const { return sigma_a + sigma_s; }
};

// Henyey-Greenstein phase function, p(cos) = (1 - g^2) / (4 pi (1 + g^2 - 2 g cos)^(3/2)), where cos
// is the cosine between the directions of travel of light before and after scattering; in a path
// traced from the camera with ray direction d, the next direction w has cos = dot(d, w)
// (g > 0: forward scattering). g = 0 is isotropic 1/(4 pi).
float henyeyGreenstein(float cos_theta, float g);
// Samples w around the current ray direction d with density henyeyGreenstein(dot(d, w), g)
// (pbrt-v4, SampleHenyeyGreenstein). Returns w; *pdf the density (solid angle).
Vec3 sampleHenyeyGreenstein(const Vec3& d, float g, float u1, float u2, float* pdf);

// A grid keyframe: the density field at one simulation time.
struct MediumKeyframe {
  float time = 0;
  openvdb::FloatGrid::ConstPtr grid;
  std::string source;  // file (and grid name) it came from, for messages
};

// How to read a grid's values.
enum class DensityQuantity : uint8_t { Extinction, SootDensity };

class Medium {
 public:
  enum class Region : uint8_t { Box, Mesh };
  ~Medium();

  // ---- construction (loader, tests, the daemon) ----
  // Homogeneous medium filling `box`: sigma_t(lambda) = extinction * shape(lambda).
  static std::shared_ptr<Medium> homogeneousBox(const std::string& name, const Bounds3& box, float extinction);
  // Homogeneous medium inside a closed triangle mesh (world space; winding does not matter,
  // inside is decided by crossing parity).
  static std::shared_ptr<Medium> homogeneousMesh(const std::string& name, const std::vector<Vec3>& triangle_corners,
                                                 float extinction);
  // Heterogeneous medium from grid keyframes (at least one; see addKeyframe). `quantity` says what
  // the grid values are. `bounds` (optional, empty = none) clips the region.
  static std::shared_ptr<Medium> heterogeneous(const std::string& name, DensityQuantity quantity,
                                               const Bounds3& bounds = Bounds3());

  // Reads grid `grid_name` from `vdb_file`, validated: file exists, grid exists, is a FloatGrid,
  // non-empty, all values finite and >= 0, background 0, finite world bounds. Throws InputError
  // naming the file and the grid.
  static MediumKeyframe readKeyframe(const std::string& vdb_file, const std::string& grid_name, float time);
  // Validates an in-memory grid the same way (source names it in messages); returns its largest
  // active value.
  static float validateGrid(const MediumKeyframe& kf);

  // Adds (or replaces, same time) a keyframe and rebuilds the majorant grid. Not concurrent with
  // lookups. Throws InputError for an invalid grid, or one whose extinction (value x scale)
  // exceeds kMaxExtinction.
  void addKeyframe(MediumKeyframe kf);
  // Removes the keyframe at exactly `time` (undoing an addKeyframe that added it); false if none.
  bool removeKeyframe(float time);
  // The largest extinction a grid may give (1/m): 10 per millimetre, far above any smoke (dense
  // smoke is below ~100 1/m), and well below where a free-flight step falls under a float's
  // resolution of the distance travelled (tracking would stall).
  static constexpr double kMaxExtinction = 1e4;

  // Optional properties (call before rendering).
  void setMassExtinction(float m2_per_kg) { mass_extinction_ = m2_per_kg; updateScale(); }
  // sigma_t(lambda) = sigma_t(lambda_ref) * (lambda / lambda_ref)^(-alpha); alpha = 0 is flat.
  void setSpectralExponent(float alpha, float lambda_ref_nm = 633.0f);
  void setAlbedo(const Spectrum& albedo);  // single-scattering albedo per band, [0,1]
  void setHenyeyGreensteinG(float g) { g_ = g; }
  void setEmission(const Spectrum& radiance);   // constant L_e
  void setEmissionTemperature(float kelvin);    // blackbody L_e = B(T)
  void setEmissionTemperatureGrid(MediumKeyframe temperature);  // B(T(x)), T from a grid (K)
  // Majorant super-voxel size in voxels (default 8); 0 = one global majorant (benchmarks).
  void setMajorantSuperVoxel(int voxels);

  // ---- queries (thread-safe, allocation-free) ----
  const std::string& name() const { return name_; }
  bool isHomogeneous() const { return keyframes_.empty(); }
  bool hasEmission() const { return emission_kind_ != EmissionKind::None; }
  bool hasScattering() const { return !albedo_.isBlack(); }
  float g() const { return g_; }
  const Spectrum& albedo() const { return albedo_; }
  // sigma_t(lambda) / sigma_ref, the spectral shape (1 at lambda_ref).
  const Spectrum& extinctionShape() const { return shape_; }
  float shapeMax() const { return shape_max_; }
  // World-space box containing the whole medium.
  const Bounds3& bounds() const { return bounds_; }
  const std::vector<MediumKeyframe>& keyframes() const { return keyframes_; }

  // Scalar reference extinction sigma_ref(p, t) in 1/m at lambda_ref (0 outside the region).
  float referenceExtinction(const Vec3& p, float time) const;
  // Spectral extinction sigma_t(p, t, lambda).
  Spectrum extinction(const Vec3& p, float time) const { return shape_ * referenceExtinction(p, time); }
  // All coefficients at (p, t).
  MediumProperties properties(const Vec3& p, float time) const;
  // Volume emission radiance L_e(p, t) (the source term is sigma_a L_e).
  Spectrum emissionRadiance(const Vec3& p, float time) const;
  bool inside(const Vec3& p) const;  // inside the region (box or closed mesh)

  // Parametric intervals [t0, t1] of ray (o + t d, 0 < t < tmax) inside the region, increasing;
  // returns their count (at most kMaxIntervals; a mesh ray crossing more is truncated).
  static constexpr int kMaxIntervals = 16;
  int regionIntervals(const Ray& ray, float tmax, float* t0, float* t1) const;

  // Majorant structure (sigma_ref majorant; multiply by shapeMax() for the spectral majorant).
  const MajorantGrid* majorantGrid() const { return majorant_.get(); }
  // Keyframe pair and blend weight at time t: value = (1 - w) * kf[i0] + w * kf[i1].
  void keyframeBlend(float time, int* i0, int* i1, float* w) const;
  float homogeneousExtinction() const { return sigma_ref_const_; }
  float voxelSize() const { return voxel_size_; }
  DensityQuantity quantity() const { return quantity_; }
  float massExtinction() const { return mass_extinction_; }

 private:
  friend class DensityLookup;
  Medium() = default;
  void updateScale();
  void rebuildMajorant();

  enum class EmissionKind : uint8_t { None, Constant, Temperature, TemperatureGrid };

  std::string name_;
  Region region_ = Region::Box;
  Bounds3 box_;     // Region::Box, or the clip box for grids (empty = none)
  Bounds3 bounds_;  // world bounds of the medium
  std::vector<Vec3> mesh_;  // Region::Mesh: 3 corners per triangle
  float sigma_ref_const_ = 0;  // homogeneous sigma_ref
  DensityQuantity quantity_ = DensityQuantity::Extinction;
  float mass_extinction_ = 8700.0f;
  float scale_ = 1.0f;  // grid value -> sigma_ref
  std::vector<MediumKeyframe> keyframes_;  // sorted by time; empty = homogeneous
  Spectrum shape_{1.0f};
  float shape_max_ = 1.0f;
  Spectrum albedo_{0.0f};
  float g_ = 0;
  EmissionKind emission_kind_ = EmissionKind::None;
  Spectrum emission_;
  float emission_temperature_ = 0;
  MediumKeyframe temperature_;
  int super_voxel_ = 8;
  float voxel_size_ = 0;  // smallest voxel edge over the keyframes (m)
  std::unique_ptr<MajorantGrid> majorant_;
  // Per keyframe (same order): its voxels copied into a dense array (null: too large), so that
  // DensityLookup reads them without walking the VDB tree (the same values, the same
  // interpolation: exact). ~90 % of a volume record's cost was the tree walk of opticalDepth.
  struct DenseVoxels;
  static std::shared_ptr<const DenseVoxels> makeDense(const openvdb::FloatGrid& grid);
  std::vector<std::shared_ptr<const DenseVoxels>> dense_;
};

using MediaList = std::vector<std::shared_ptr<Medium>>;

// Point lookups in one medium at one time, caching OpenVDB accessors between calls (use one per
// thread and ray; cheap to construct, allocation-free). Medium::properties() etc. build one per call.
class DensityLookup {
 public:
  DensityLookup(const Medium& medium, float time);
  // sigma_ref(p) in 1/m (0 outside the region).
  float referenceExtinction(const Vec3& p);
  MediumProperties properties(const Vec3& p);
  Spectrum emissionRadiance(const Vec3& p);
  // sum_k referenceExtinction(ray.at(t0 + (k + 0.5) dt)), k < steps (opticalDepth's midpoint rule);
  // on dense keyframes the points are stepped in index space (the same values to float rounding).
  double midpointSum(const Ray& ray, float t0, float dt, int steps);
  const Medium& medium() const { return *medium_; }

 private:
  const Medium* medium_;
  int i0_ = 0, i1_ = 0;
  float w_ = 0;
  const Medium::DenseVoxels* d0_ = nullptr;  // dense copies of keyframes i0_ / i1_ (else the accessors)
  const Medium::DenseVoxels* d1_ = nullptr;
  std::optional<openvdb::FloatGrid::ConstUnsafeAccessor> a0_, a1_, temp_;
};

// ---- transport through all media of a scene (their coefficients add) ----

// Majorant segment of one medium along a ray: sigma_maj (spectral majorant, 1/m, >= sigma_t(lambda)
// for every band) constant on [t0, t1].
struct MajorantSegment {
  float t0 = 0, t1 = 0, sigma_maj = 0;
};

// Iterates the majorant segments of one medium along ray (0 < t < tmax) at time `time`, in order:
// region intervals x majorant-grid cells (3D DDA, Amanatides & Woo 1987). Allocation-free.
class MajorantIterator {
 public:
  MajorantIterator() = default;
  MajorantIterator(const Medium& medium, const Ray& ray, float tmax, float time);
  bool next(MajorantSegment* seg);

 private:
  const Medium* medium_ = nullptr;
  Ray ray_;
  float time_ = 0;
  int count_ = 0, current_ = -1;
  float t0_[Medium::kMaxIntervals], t1_[Medium::kMaxIntervals];
  // DDA state within the current interval
  bool dda_active_ = false;
  int cell_[3] = {0, 0, 0}, step_[3] = {0, 0, 0};
  float t_next_[3] = {0, 0, 0}, t_delta_[3] = {0, 0, 0};
  float t_cursor_ = 0;
  int i0_ = 0, i1_ = 0;
  float w_ = 0;
  bool startInterval();
};

// Optical depth integral of sigma_t(lambda) along the segment a -> b at time t, deterministic
// (exact for homogeneous media, midpoint quadrature with steps of `step_voxels` voxels for grids,
// half a voxel by default; coarser steps for estimates that only rank, as the volume cache's
// placement probe). Path-averaged extinction (FDSVisMap, Jin) is opticalDepth / |b - a|.
Spectrum opticalDepth(const MediaList& media, const Vec3& a, const Vec3& b, float time, float step_voxels = 0.5f);

// Unbiased transmittance estimate exp(-integral sigma_t) along a -> b at time t: analytic for
// homogeneous media, ratio tracking (Cramer 1978; Novak et al. 2014) against the majorant grid
// for heterogeneous ones, with Russian roulette once every band is below 0.1.
Spectrum transmittance(const MediaList& media, const Vec3& a, const Vec3& b, float time, TrackingRng& rng);
// The same for one medium along ray (unit direction) over 0 < t < len.
Spectrum transmittance(const Medium& medium, const Ray& ray, float len, float time, TrackingRng& rng);

// Result of free-flight sampling.
struct MediumEvent {
  enum Kind : uint8_t { Escaped, Scattered, Absorbed };
  Kind kind = Escaped;
  float t = 0;                      // ray parameter of the scattering event
  Vec3 p;                           // its position
  const Medium* medium = nullptr;   // the medium that scattered (its phase function applies)
};

// Free-flight sampling with spectral tracking (Kutz, Habel, Li, Novak 2017, "Spectral and
// decomposition tracking", history-aware probabilities from the path throughput) against the
// spectral majorant (max over bands) of every medium along ray (0 < t < tmax), at time `time`.
// `beta` (path throughput) is updated with the collision weights; volume emission met on the way
// is added to `L` as beta * sigma_a * L_e / sigma_maj at every tentative collision (pbrt-v4
// volpath). On Scattered the caller samples the phase function of event.medium at event.p; on
// Absorbed the path ends; on Escaped the ray reached tmax (surface or infinity) with beta already
// weighted by the transmittance. Media that neither scatter nor emit are not tracked: beta is
// multiplied by their transmittance (analytic / ratio tracking) up to the event.
MediumEvent sampleFreeFlight(const MediaList& media, const Ray& ray, float tmax, float time, TrackingRng& rng,
                             Spectrum& beta, Spectrum& L);

}  // namespace smokevis
