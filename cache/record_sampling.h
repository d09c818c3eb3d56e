#pragma once
// The Monte Carlo samples a record is built from, shared by ARIC and the Ward baselines (same
// sampler, same sample counts, so the comparison is fair).
//
// Hemisphere: M x N cells (M elevation, N = 3M azimuth; Ward & Heckbert 1992, as Mitsuba 0.6), cosine
// weighted: sin^2(theta_j) = (j + xi_1)/M, phi_k = 2 pi (k + xi_2)/N, jitter (xi_1, xi_2) from the
// Owen-scrambled Sobol sampler (core/sampler.h) on the record's own stream. Each cell traces one
// path for the radiance *reflected* at its first hit (PathStart::first_emission = false: emission
// seen directly from the record is the direct part, estimated apart), unlimited bounces.
//   E_indirect = pi / (M N) sum L_jk.
// Direct: `direct_samples` light samples (core/light_sampler.h, NEE without MIS), each an equivalent
// source with its visibility at the record; delta lights (point, spot, directional) get one exact
// source each when there are at most kMaxExactDeltaLights of them.
#include <cstdint>
#include <vector>

#include "cache/equivalent_sources.h"
#include "core/integrator.h"
#include "core/sampler.h"

namespace smokevis {

struct HemisphereSample {
  Vec3 wi;             // world direction (unit)
  float cos_theta = 0; // n . wi
  float dist = kInfinity;  // to the first hit (infinity: escaped)
  Vec3 hit_p, hit_n;   // first hit and its normal facing the record
  Spectrum L;          // radiance reflected towards the record (no direct emission)
  int j = 0, k = 0;    // cell (elevation, azimuth)
};

struct HemisphereGather {
  int M = 0, N = 0;
  std::vector<HemisphereSample> s;  // j-major: index j * N + k
  Spectrum E;                       // indirect irradiance estimate
  double var_lux = 0;               // variance of the per-cell photometric estimates
  uint64_t rays = 0;
  uint64_t nonfinite = 0;
};

constexpr int kMaxExactDeltaLights = 32;

// M = max(2, round(sqrt(samples / 3))), N = 3M.
void hemisphereResolution(int samples, int* M, int* N);

// Traces the hemisphere at (p, n) with frame f (f.z = n), sampler stream `stream`.
void gatherHemisphere(const PathTracer& pt, const Vec3& p, const Frame& f, int samples, uint64_t seed,
                      uint64_t stream, HemisphereGather* out);

// [choice] docs/method.md "Equivalent sources": a hemisphere hit is a Lambertian reflector source
// (equivalent_sources.h) down to this patch cosine towards the record, n_i . -omega_i, and isotropic
// only below it, where I_i / cos_i would overflow. Was 0.1: the isotropic form holds a grazing
// patch's intensity when P moves, while the patch's true contribution grows as cos_i(omega') /
// cos_i(omega_i) (up to 10x) on the side facing it and falls at most to 0 on the other, so on
// average it under-estimates: the Cornell box's ARIC images were 4.8 % too dark at rho = 0.1.
constexpr float kReflectorMinCos = 1e-3f;

// The equivalent source of hemisphere sample h of a gather with `cells` cells (E = pi/cells sum L):
// Reflector (or Isotropic below kReflectorMinCos) at the hit, Directional for an escaped ray.
// False for a black sample or a non-finite intensity (no source).
bool hemisphereSource(const HemisphereSample& h, float cells, EquivalentSource* e);

// Harmonic mean distance R = n / sum_i 1/d_i of a gather's samples: over all n samples, escaped
// ones counting as 1/d = 0 (Ward, Rubinstein & Clear 1988: the HMDIC radius), or (hits_only) over
// the n samples that hit a surface, the distance scale of the surfaces around the record whatever
// lies open. Infinity when no sample hits a surface.
float harmonicMeanDistance(const HemisphereGather& g, bool hits_only = false);

// [choice] docs/method.md "Axis lengths": an adaptive axis (surface and volume ARIC records) starts
// at most this fraction of the record's harmonic-mean surface distance R long (Ward's valid radius
// a R with a = 0.5). Without it the axes ran to the walls (up to r_max = 0.32 x the scene extent)
// and the second-order model was extrapolated over metres: the haze room's error stopped at 4.5 %
// whatever chi and rho, and the surface equivalent sources' re-estimate drifted low as P neared the
// surfaces around the record, sampled sparsely from x_R.
constexpr float kAxisHarmonicCap = 0.5f;

// Adds the direct-light equivalent sources at (p, n) to `eq` and returns E_direct at p (visible
// ones). *var_lux gets the variance of the mean's photometric value (0 for exact sources).
Spectrum gatherDirect(const PathTracer& pt, const Scene& scene, const Vec3& p, const Vec3& n, int samples,
                      uint64_t seed, uint64_t stream, EquivalentSources* eq, double* var_lux, uint64_t* rays);

// Record streams (disjoint from pixel streams, which have y < 2^31 in the high word).
inline uint64_t recordStream(uint64_t key, uint32_t what) {
  return hashCombine(0x5245434f52440000ull + what, key) | (1ull << 63);
}

}  // namespace smokevis
