#pragma once
// ARIC surface record (Ribardiere, Carre, Bouatouch, "Adaptive Records for Irradiance Caching",
// CGF 2011; METHOD.md section 2). A record R at x_R with normal n_R and tangent frame (u, v) has 8
// axes a_k = cos(k pi/4) u + sin(k pi/4) v, each with a length d_k, second-order translational
// coefficients (G1_k, G2_k) and second-order rotational coefficients (Grot1_k, Grot2_k), all
// spectral. E stores direct + indirect irradiance, so rendering from records needs no shadow ray.
//
// Zone (METHOD 2.3): P is projected onto R's tangent plane; at azimuth phi inside sector
// [k1, k2 = k1 + 1] (beta = pi/4) the boundary point P' lies on the segment P1 P2
// (P_j = x_R + d_j a_j):
//   |RP'| = d1 d2 sin(beta) / (d2 sin(beta - phi) + d1 sin(phi)),
//   tau   = |P1 P'| / |P1 P2| = d1 sin(phi) / (d2 sin(beta - phi) + d1 sin(phi)).
// Inside iff |RP| < |RP'|.
//
// Contribution (METHOD 2.5): with Delta = |RP| and alpha the angle between n_P and n_R,
//   E_Tr(P)  = (1 - tau) Etilde_k1(r d_k1) + tau Etilde_k2(r d_k2),  Etilde_k = E + G1_k D + G2_k D^2/2,
//              r = |RP| / |RP'| (the slide takes both at Delta: docs/method.md "Between two axes")
//   E_Rot(P) = (1 - psi/beta) C_j1(alpha) + (psi/beta) C_j2(alpha),  C_j = Grot1_j a + Grot2_j a^2/2
// where psi is the azimuth of n_P's tilt (its projection on the tangent plane) measured from axis j1.
// The slide writes (psi/beta) on the k1 term; that gives the *far* axis the full weight as psi -> 0,
// so the ordering is reversed here (docs/method.md). E_Rot is the correction part only (E counted
// once, in E_Tr).
//   w(P) = (|RP'|/|RP| - 1)(1 - alpha/alpha_max),   E(P) = sum_R w_R E_R(P) / sum_R w_R
// (times the record's spatio-temporal fade w_f, METHOD.md 4.3, when it has one).
#include <cstdint>

#include "core/spectrum.h"
#include "core/vecmath.h"

namespace smokevis {

constexpr int kAricAxes = 8;
constexpr float kAricBeta = kPi / 4.0f;  // angle between consecutive axes

// Where a tangent-plane point falls in the pseudo-elliptic zone.
struct ZoneLocation {
  int k1 = 0, k2 = 1;   // sector's axes (k2 = (k1 + 1) mod 8)
  float tau = 0;        // |P1 P'| / |P1 P2|
  float rp = 0;         // |RP| (tangent-plane distance)
  float rpp = 0;        // |RP'| (times zone_scale in the lookups' tests)
  float zone_rpp = 0;   // |RP'| of the zone as stored, what the value model scales by
  bool inside() const { return rp < rpp; }
};

// Zone geometry from the 8 axis lengths only: (x, y) are the coordinates of P in the (u, v) frame.
ZoneLocation locateInZone(const float len[kAricAxes], float x, float y);
// |RP'| for an azimuth theta in [0, 2 pi) (the boundary radius), for drawing and bounds.
float zoneRadius(const float len[kAricAxes], float theta);

struct AricRecord {
  Vec3 p;        // x_R
  Vec3 n;        // n_R (unit)
  Vec3 u, v;     // tangent frame; axis k = cos(k beta) u + sin(k beta) v
  float len[kAricAxes] = {};  // axis lengths d_k (m)
  Spectrum E;                 // direct + indirect irradiance at x_R (W m^-2 nm^-1)
  Spectrum G1[kAricAxes], G2[kAricAxes];        // dE/dDelta, d2E/dDelta2 along each axis (per m, m^2)
  Spectrum Grot1[kAricAxes], Grot2[kAricAxes];  // dE/dalpha, d2E/dalpha2 tilting towards each axis
  float E_stderr_lux = 0;     // standard error of photometric(E) from the record's own samples
  // Weight factor of the record in lookups: the spatio-temporal fade w_f(t) of the record this one
  // was formed from (cache/spatiotemporal_aric.h), 1 for plain records; not stored in snapshots.
  float fade = 1.0f;
  uint32_t id = 0;            // creation order (deterministic)

  Vec3 axis(int k) const {
    const float a = float(k) * kAricBeta;
    return u * std::cos(a) + v * std::sin(a);
  }
  float maxLength() const {
    float m = 0;
    for (float l : len) m = l > m ? l : m;
    return m;
  }
  // Axis-aligned box around the zone scaled by `scale` (the disc of radius scale * max d_k in the
  // tangent plane, with the out-of-plane slab), for the spatial index.
  Bounds3 bounds(float scale = 1.0f) const;
  // The tighter box of the zone itself (zone_scale 1): the 8 axis ends and x_R, the plane slab
  // (|h| <= max_plane_offset |RP'| <= 0.1 max d_k), widened by 1e-3 max d_k + 1e-6 of the
  // coordinates against rounding.
  Bounds3 zoneBounds() const;
  // No NaN/Inf anywhere, lengths > 0.
  bool isFinite() const;
  // Memory of one record as stored (bytes).
  static constexpr size_t bytes() { return sizeof(AricRecord); }
};

struct AricLookupParams {
  float alpha_max = 20.0f * kPi / 180.0f;  // largest normal deviation (rad)
  // P more than this fraction of |RP'| off R's tangent plane is not in the zone (a parallel
  // surface just above the record, e.g. a shelf over a floor).
  float max_plane_offset = 0.1f;
  // Ward's in-front test: reject when (P - x_R).(n_P + n_R)/2 < -front_eps * max(|RP|, 1e-6 m).
  float front_eps = 0.05f;
  // Zones scaled by this factor (1 = as stored); the render's second try for points no zone covers.
  float zone_scale = 1.0f;
};

// A lookup point (p, n) prepared once for all the records it is tested against. The tests below
// start with cheap conservative rejects that need no trigonometry per record (normal cone from
// n.n_R and |n x n_R|^2; the zone inside the disc of radius max d_k; the plane slab; the front
// test), then make the exact tests on what is left: the same decisions and the same values as
// testing every record exactly, bit for bit (each cheap reject only rejects what an exact test
// rejects, with a margin far above float rounding).
struct AricQuery {
  AricQuery(const Vec3& p_, const Vec3& n_, const AricLookupParams& lp_);
  Vec3 p, n;
  AricLookupParams lp;
  // n.n_R = c > 0 and |n x n_R|^2 > c^2 tan2_reject => alpha > alpha_max (tan^2 of alpha_max
  // widened by 0.1% + 1e-6 rad; +inf when that reaches pi/2).
  float tan2_reject;
};

// What the value model needs of a record that covers the query point.
struct AricHit {
  ZoneLocation z;  // zone location, |RP'| scaled by zone_scale
  float alpha = 0; // angle between n_P and n_R
  float w = 0;     // weight (aricWeight only)
};

// The zone tests: P inside the (zone_scale-scaled) zone, within the plane slab, not in front of R,
// alpha < alpha_max. No weight, no value (the fill's coverage test).
bool aricInZone(const AricRecord& R, const AricQuery& q, AricHit* hit);
// The zone tests and w_R(P) > 0 (hit->w). For |RP| -> 0 the weight is capped at kAricMaxWeight
// (the record then dominates).
constexpr float kAricMaxWeight = 1e6f;
bool aricWeight(const AricRecord& R, const AricQuery& q, AricHit* hit);
// acc += hit.w * (E_Tr + E_Rot)(P), each band clamped >= 0 before weighting: the same numbers as
// adding aricContribution's weighted_value, without the temporary spectra.
void aricAccumulate(const AricRecord& R, const AricQuery& q, const AricHit& hit, Spectrum* acc);

// Weight and contribution w_R(P) * (E_Tr + E_Rot) of one record at (p, n). Returns false (and
// leaves outputs untouched) if P is outside the zone, in front of R, or alpha >= alpha_max.
bool aricContribution(const AricRecord& R, const AricQuery& q, float* weight, Spectrum* weighted_value);
bool aricContribution(const AricRecord& R, const Vec3& p, const Vec3& n, const AricLookupParams& lp,
                      float* weight, Spectrum* weighted_value);

// The record's extrapolated irradiance at (p, n) (E_Tr + E_Rot, no weight), clamped >= 0 per band;
// ignores the zone test (used by fitting and tests). `loc` may be null.
Spectrum aricExtrapolate(const AricRecord& R, const Vec3& p, const Vec3& n, ZoneLocation* loc = nullptr);

}  // namespace smokevis
