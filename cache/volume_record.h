#pragma once
// Volume ARIC record (Ribardiere, Carre, Bouatouch, "Adaptive records for volume irradiance
// caching", The Visual Computer 27(6-8), 2011; METHOD.md section 3; docs/method.md "Volume ARIC").
//
// Stored quantity ([choice]): the spectral FLUENCE (scalar irradiance) phi(x) = integral over S^2 of
// L(x, w) dw, in W m^-2 nm^-1, from every source (direct light = single scattering, light from
// surfaces, light scattered by the medium = multiple scattering). The in-scattered radiance of an
// isotropic medium is applied at lookup:  L_s(x) = sigma_s(x) phi(x) / (4 pi).  phi is smooth where
// sigma_s is not (smoke edges), so records stay valid across density steps that would break a
// stored sigma_s phi.
//
// Zone: 18 axes a_k around x_R, the 6 face directions +-x, +-y, +-z and the 12 edge directions
// (+-1,+-1,0)/sqrt2, (+-1,0,+-1)/sqrt2, (0,+-1,+-1)/sqrt2. They are the vertices of the octahedron
// subdivided once: each of its 8 octant triangles (corners = face axes) is split at its edge
// midpoints (= edge axes) into 4 sub-triangles, 32 spherical triangles whose corners are axes. For
// P, the triangle (k1,k2,k3) containing the direction u = (P - x_R)/|P - x_R| is found from the signs
// of u (octant) and, with |u| in the positive octant, the corner sub-triangle of axis x iff
// |ux| > |uy| + |uz| (the great circle through the two adjacent edge axes), y and z alike, else the
// central one. With the axis end points E_k = x_R + d_k a_k, the zone's boundary over that triangle
// is the flat triangle E1 E2 E3: solving u = sum c_k d_k a_k (c = diag(1/d) A^-1 u, A = [a1 a2 a3]
// precomputed per triangle) gives the boundary point
//   P' = x_R + u / (c1 + c2 + c3),   |RP'| = 1 / sum c_k,   barycentrics b_k = c_k / sum c_k >= 0.
// P is inside iff |RP| < |RP'|; weight w = |RP'|/|RP| - 1 (0 on the boundary, as surface ARIC).
//
// Value (METHOD 3.3): per axis a second-order radial model phi_k(D) = phi + G1_k D + G2_k D^2/2,
// interpolated barycentrically: phi_R(P) = sum_k b_k phi_k(m d_k), m = |RP| / |RP'|, clamped >= 0
// (the slide's phi_k(|RP|) for spherical records; volumeModelAt below).
// G1, G2 are fitted to the fluence re-estimated from the record's equivalent point sources with
// V_Tr = V tau (visibility and transmittance from each source to P); no rotational gradients.
//
// Spherical baseline (issue 7): the same record with one radius for every direction (Ward-style
// radius from the minimum or harmonic-mean distance), |RP'| = radius, same weight and gradients.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "cache/taylor_fit.h"  // AxisPassSamples
#include "core/spectrum.h"
#include "core/vecmath.h"

namespace smokevis {

constexpr int kVolumeAxes = 18;
constexpr int kVolumeTriangles = 32;

// Unit axis k (0..5 faces +x,-x,+y,-y,+z,-z; 6..17 edges).
const Vec3& volumeAxis(int k);
// Corner axes of spherical triangle t (counter-clockwise seen from outside).
const int* volumeTriangleCorners(int t);
// The triangle containing unit (or any non-zero) direction u.
int volumeTriangleOf(const Vec3& u);
// Barycentric coordinates of direction u with respect to the unit corner axes of triangle t
// (c = A^-1 u, unnormalised; all >= 0 up to rounding when t = volumeTriangleOf(u)).
void volumeTriangleCoords(int t, const Vec3& u, float c[3]);

struct VolumeZoneLocation {
  int tri = 0;
  int k[3] = {0, 0, 0};   // corner axes
  float b[3] = {0, 0, 0}; // barycentrics of P' (>= 0, sum 1)
  float rp = 0;           // |RP|
  float rpp = 0;          // |RP'|
  bool inside() const { return rp < rpp; }
};

// Zone location of offset d = P - x_R for axis lengths len (all > 0). d = 0: rp = 0, tri of +x.
VolumeZoneLocation locateInVolumeZone(const float len[kVolumeAxes], const Vec3& d);

// Kinds of equivalent point sources (seed slide "Nouvelles sources ponctuelles equivalentes").
enum class VolumeSourceKind : uint8_t { Direct, SurfaceIndirect, VolumeIndirect };

// One equivalent point source: its fluence at P is  I / |x_i - P|^2 * V_Tr(x_i, P)  (1/N folded into
// I), or I * V_Tr for a directional source (pos is then the unit direction towards the light).
struct VolumeSource {
  Vec3 pos;
  Spectrum I;
  int32_t light = -1;  // scene light for Direct sources (-1 otherwise)
  VolumeSourceKind kind = VolumeSourceKind::Direct;
  bool directional = false;
};

struct VolumeRecord {
  Vec3 p;                          // x_R
  float len[kVolumeAxes] = {};     // axis lengths d_k (m); all equal for spherical records
  bool spherical = false;          // baseline: |RP'| = len[0] in every direction
  Spectrum phi;                    // fluence at x_R (W m^-2 nm^-1)
  Spectrum G1[kVolumeAxes], G2[kVolumeAxes];  // d phi / dD, d2 phi / dD2 along each axis
  float phi_stderr_rel = 0;        // relative standard error of photometric(phi) from its samples
  float fade = 1.0f;               // weight factor: spatio-temporal fade w_f(t) (1 for plain records; not stored)
  uint32_t id = 0;                 // creation order (deterministic)

  float maxLength() const;
  // Box around the zone (x_R and the 18 end points, or the sphere), for the spatial index.
  Bounds3 bounds() const;
  // No NaN/Inf anywhere, lengths > 0.
  bool isFinite() const;
  static constexpr size_t bytes() { return sizeof(VolumeRecord); }
};

// Zone location of P in record R (spherical records: b = (1,0,0) on the triangle's first corner
// with equal lengths, so the model is the per-axis one of that triangle).
VolumeZoneLocation locate(const VolumeRecord& R, const Vec3& P);
// The record's extrapolated fluence at P, clamped >= 0 per band (no zone test).
Spectrum volumeExtrapolate(const VolumeRecord& R, const Vec3& P);

// P's place in R's zone without |RP| (the render's lookup, docs/method.md "Volume render"):
//   s = |RP| / |RP'|  (< 1 inside),  the triangle's corner axes k and P's barycentrics b.
// Computed from d = P - x_R directly: c = diag(1/d_k) A^-1 d is |RP| times the unit direction's c,
// so s = c1 + c2 + c3 and b = c / s. This needs no square root and no normalisation, which makes
// rejecting a record cheap. Spherical records: s = |d| / radius. d = 0: s = 0, the +x triangle.
// m: the fraction of each corner axis' length its model is taken at; s for adaptive records
// (|RP| / |RP'|), and for spherical ones (the baseline) |RP| / radius, i.e. the common D = |RP|.
struct VolumeZoneFraction {
  int k[3] = {0, 0, 0};
  float b[3] = {1, 0, 0};
  float s = 0;
  float m = 0;
};
VolumeZoneFraction zoneFraction(const VolumeRecord& R, const Vec3& d);
// The record's model at the fraction m of the axis lengths in the direction of f, clamped >= 0
// per band: sum_i b_i (phi + G1_ki D_i + G2_ki D_i^2 / 2), D_i = m d_ki. With m = f.m for an
// adaptive record this is exact for a linear field ([choice] docs/method.md "Value model"):
// b_i D_i = (A^-1 (P - x_R))_i, P's coordinates on the three corner axes. The slide's common
// D = |RP| makes the gradient term short inside a triangle (sum_i b_i a_ki is shorter than 1).
Spectrum volumeModelAt(const VolumeRecord& R, const VolumeZoneFraction& f, float m);

constexpr float kVolumeMaxWeight = 1e6f;
// Weight w = |RP'|/|RP| - 1 (capped at kVolumeMaxWeight) and w * phi_R(P); false if P is outside.
bool volumeContribution(const VolumeRecord& R, const Vec3& P, float* weight, Spectrum* weighted_value);

// Parametric intervals [t0, t1] (sorted, disjoint, within [tmin, tmax]) where o + t d lies inside
// R's zone (the union of the 32 tetrahedra x_R E1 E2 E3, or the sphere). Returns their count
// (<= max_out; extra ones are merged into the last).
int zoneIntervals(const VolumeRecord& R, const Ray& ray, float tmin, float tmax, float* t0, float* t1, int max_out);

// ---- fitting the axes (METHOD 3.2-3.3) ----
struct VolumeFitParams {
  float rho = 0.1f;               // relative tolerance of the second-order model (illumination test)
  int samples = 8;                // evaluations per axis and pass
  int max_passes = 4;             // re-fits on a shortened axis
  float min_length = 0.0f;        // never cut below this (r_min)
  // Cut where the medium's extinction differs from the record's by more than this fraction of
  // max(sigma(x_R), sigma(P)) ([choice], docs/method.md); <= 0 disables.
  float medium_variation = 0.5f;
};

struct VolumeAxisFit {
  float length = 0;
  Spectrum G1, G2;
  int evaluations = 0;
  bool cut_light = false, cut_medium = false;
};

// Weighted least squares of (G1, G2) through phi0 on (D_j, F_j), weights 1/Y(F_j)^2 (relative).
void fitSecondOrder(const Spectrum& phi0, const float* D, const Spectrum* F, int m, Spectrum* G1, Spectrum* G2);

// Fits one axis: the medium cut first (sigma(D) sampled at `samples` points, the axis ends before
// the first point that fails), then passes of `samples` evaluations F_j = value(D_j), D_j = L j/M;
// when the fitted model misses some F_j by more than rho (photometric, relative), L becomes the last
// good D before it (or L/M if none) and the axis is refitted there; at most max_passes passes, never
// below min_length.
template <class ValueFn, class SigmaFn>
VolumeAxisFit fitVolumeAxis(const Spectrum& phi0, float length, const VolumeFitParams& p, ValueFn&& value,
                            SigmaFn&& sigma) {
  const int M = std::min(std::max(p.samples, 2), AxisPassSamples::kMax);
  VolumeAxisFit out;
  float L = std::max(length, p.min_length);
  if (p.medium_variation > 0) {
    const float s0 = sigma(0.0f);
    for (int j = 1; j <= M; ++j) {
      const float D = L * float(j) / float(M);
      const float s = sigma(D);
      const float ref = std::max(s0, s);
      if (ref > 0 && std::fabs(s - s0) > p.medium_variation * ref) {
        L = std::max(L * float(j - 1) / float(M), std::max(p.min_length, L / float(M)));
        out.cut_medium = true;
        break;
      }
    }
  }
  const double y0 = photometric(phi0);
  AxisPassSamples samples;  // the previous pass's values are kept (cache/taylor_fit.h)
  const float* D = samples.D;
  const Spectrum* F = samples.F;
  for (int pass = 0; pass < std::max(p.max_passes, 1); ++pass) {
    samples.evaluate(L, M, value, &out.evaluations);
    fitSecondOrder(phi0, D, F, M, &out.G1, &out.G2);
    int fail = -1;
    if (p.rho > 0)
      for (int j = 0; j < M; ++j) {
        const double ym = photometric(phi0 + out.G1 * D[j] + out.G2 * (0.5f * D[j] * D[j]));
        const double yf = photometric(F[j]);
        const double den = std::max(std::fabs(yf), 1e-6 * std::fabs(y0) + 1e-30);
        if (std::fabs(ym - yf) / den > p.rho) {
          fail = j;
          break;
        }
      }
    out.length = L;
    if (fail < 0) return out;
    out.cut_light = true;
    const float next = fail > 0 ? D[fail - 1] : L / float(M);
    if (next <= p.min_length) {
      L = p.min_length;
      if (pass + 1 >= p.max_passes) break;
      continue;
    }
    L = next;
  }
  // Last pass failed: fit on the final length (the model is then the best available there).
  samples.evaluate(L, M, value, &out.evaluations);
  fitSecondOrder(phi0, D, F, M, &out.G1, &out.G2);
  out.length = L;
  return out;
}

}  // namespace smokevis
