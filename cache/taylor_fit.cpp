#include "cache/taylor_fit.h"

#include <cmath>

namespace smokevis {

void fitTaylor(const Spectrum& E0, const float* D, const Spectrum* F, const float* w, int m, Spectrum* G1,
               Spectrum* G2) {
  // Rows (D, D^2/2), target F - E0: normal equations [a b; b c] (g1, g2) = (p, q).
  double a = 0, b = 0, c = 0;
  for (int j = 0; j < m; ++j) {
    const double d = D[j], e = 0.5 * d * d;
    a += w[j] * d * d;
    b += w[j] * d * e;
    c += w[j] * e * e;
  }
  const double det = a * c - b * b;
  const bool two = m >= 2 && det > 1e-12 * a * c;
  for (int k = 0; k < kSpectrumBands; ++k) {
    double p = 0, q = 0;
    for (int j = 0; j < m; ++j) {
      const double d = D[j], r = double(F[j].v[k]) - double(E0.v[k]);
      p += w[j] * d * r;
      q += w[j] * 0.5 * d * d * r;
    }
    if (two) {
      G1->v[k] = float((c * p - b * q) / det);
      G2->v[k] = float((a * q - b * p) / det);
    } else {
      G1->v[k] = a > 0 ? float(p / a) : 0.0f;
      G2->v[k] = 0.0f;
    }
  }
}

}  // namespace smokevis
