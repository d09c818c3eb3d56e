#pragma once
// Second-order Taylor model along one record axis, fitted to equivalent-source values, and the rho
// test that cuts the axis where the model departs from them (METHOD.md 2.5-2.6). Generic over what
// is evaluated (surface irradiance, volume fluence, a rotated normal), so surface, volume and
// spatio-temporal records share it:
//
//   model  Etilde(D) = E0 + G1 D + G2 D^2 / 2    (through the record's own value at D = 0)
//   fit    weighted least squares on samples F_j = value(D_j), D_j = L j / M (j = 1..M), weights
//          1 / Y(F_j)^2 (relative error, Y = photometric value), per band with a shared 2x2 system
//   rho    the axis is cut at the last sample before the first j with
//          |Y(Etilde(D_j)) - Y(F_j)| / Y(F_j) > rho (at the first sample if j = 1), and the model
//          is refitted on M samples over the shorter axis and tested again, until every sample
//          passes (at most `max_iterations` rounds; never below `min_length`). The kept model is
//          thus checked at M points spread over its whole final length.
// [choice] least squares over the axis rather than the analytic derivatives at D = 0: exact
// derivatives fit only near the record, least squares fits the whole kept axis, so axes are longer
// for the same rho (tests/cache/taylor_fit_test.cpp compares both on a point light).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/spectrum.h"

namespace smokevis {

struct TaylorFit {
  float length = 0;     // kept axis length
  Spectrum G1, G2;      // first and second derivative coefficients
  int evaluations = 0;  // value() calls made
  bool cut = false;     // true if the rho test shortened the axis
};

struct RhoTestParams {
  float rho = 0.1f;        // relative tolerance; <= 0 or inf disables the cut (fit only)
  int samples = 8;         // M samples along the axis
  int max_iterations = 6;  // shrink-and-refit rounds
  float min_length = 0;    // never cut below this
};

// Least-squares fit of (G1, G2) through E0 on samples (D_j, F_j), j < m; weights w_j.
void fitTaylor(const Spectrum& E0, const float* D, const Spectrum* F, const float* w, int m, Spectrum* G1,
               Spectrum* G2);
inline Spectrum taylorValue(const Spectrum& E0, const Spectrum& G1, const Spectrum& G2, float D) {
  return E0 + G1 * D + G2 * (0.5f * D * D);
}

// One pass's samples D_j = L (j + 1) / M, F_j = value(D_j), j < M, keeping the previous pass's:
// where a point coincides with one of them its value is taken from it, at its D (value() is
// deterministic, so the fit is the same). A pass shortened to the previous pass's D_{f-1} (f: its
// first point failing the rho test) shares gcd(f, M) of its M points with it (1 for f = 0);
// "coincides" is within 1e-5 L, as the two computations of D round differently.
struct AxisPassSamples {
  static constexpr int kMax = 32;
  float D[kMax];
  Spectrum F[kMax];
  int m = 0;
  template <class ValueFn>
  void evaluate(float L, int M, ValueFn&& value, int* evaluations) {
    M = std::clamp(M, 0, kMax);  // the callers' M is within; this bounds the copies for the compiler
    float D1[kMax];
    Spectrum F1[kMax];
    for (int j = 0; j < M; ++j) {
      const float d = L * float(j + 1) / float(M);
      int hit = -1;
      for (int q = 0; q < m && hit < 0; ++q)
        if (std::fabs(D[q] - d) <= 1e-5f * L) hit = q;
      if (hit >= 0) {
        D1[j] = D[hit];
        F1[j] = F[hit];
      } else {
        D1[j] = d;
        F1[j] = value(d);
        ++*evaluations;
      }
    }
    std::copy(D1, D1 + M, D);
    std::copy(F1, F1 + M, F);
    m = M;
  }
};

// value(D) -> Spectrum: the reference (e.g. equivalent sources with visibility) at distance D.
template <class ValueFn>
TaylorFit fitAxisWithRhoTest(const Spectrum& E0, float length, const RhoTestParams& p, ValueFn&& value) {
  constexpr int kMax = AxisPassSamples::kMax;
  const int M = std::min(std::max(p.samples, 2), kMax);
  const bool test = p.rho > 0 && p.rho < 1e30f;
  const double y0 = photometric(E0);
  float w[kMax];
  double Y[kMax];
  AxisPassSamples pass;
  const float* D = pass.D;
  const Spectrum* F = pass.F;
  TaylorFit out;
  float L = std::max(length, p.min_length);
  for (int it = 0;; ++it) {
    pass.evaluate(L, M, value, &out.evaluations);
    for (int j = 0; j < M; ++j) Y[j] = photometric(F[j]);
    // Weights 1/Y^2 normalised by Y(E0)^2, or, for a black record (E0 = 0: a surface in dense
    // smoke or in shadow), by the largest sample's; 1/Y^2 alone overflowed the float to inf when
    // the samples were black too (Y floored at 1e-30) and made G1 NaN (FDS corridor: 114 records).
    double ymax = 0;
    for (int j = 0; j < M; ++j) ymax = std::max(ymax, std::fabs(Y[j]));
    const double s = y0 > 0 ? y0 : ymax;
    for (int j = 0; j < M; ++j) {
      const double yref = std::max(std::fabs(Y[j]), 1e-3 * s + 1e-30);
      w[j] = float(s > 0 ? 1.0 / (yref * yref) * (s * s) : 1.0);
    }
    fitTaylor(E0, D, F, w, M, &out.G1, &out.G2);
    out.length = L;
    if (!test) return out;
    int fail = -1;
    for (int j = 0; j < M; ++j) {
      const double ym = photometric(taylorValue(E0, out.G1, out.G2, D[j]));
      const double den = std::max(std::fabs(Y[j]), 1e-6 * std::fabs(y0) + 1e-30);
      if (std::fabs(ym - Y[j]) / den > p.rho) {
        fail = j;
        break;
      }
    }
    if (fail < 0) return out;
    out.cut = true;
    // Shrink to the last good sample (or the first sample) and refit on M new samples there.
    const float next = std::max(fail >= 1 ? D[fail - 1] : D[0], p.min_length);
    if (L <= p.min_length || it >= p.max_iterations) {
      out.length = std::max(fail >= 1 ? D[fail - 1] : p.min_length, p.min_length);
      return out;
    }
    L = next;
  }
}

}  // namespace smokevis
