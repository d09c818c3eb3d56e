#include "cache/temporal_aric_record.h"

#include <algorithm>
#include <cmath>

namespace smokevis {

namespace {
Spectrum mix(const Spectrum& a, float ca, const Spectrum& b, float cb, const Spectrum& c, float cc) {
  Spectrum r;
  for (int i = 0; i < kSpectrumBands; ++i) r[i] = ca * a[i] + cb * b[i] + cc * c[i];
  return r;
}
}  // namespace

AricRecord TemporalTraits<AricRecord>::combine(const AricRecord& a, double ca_d, const AricRecord& b, double cb_d,
                                               const AricRecord& c, double cc_d) {
  const float ca = float(ca_d), cb = float(cb_d), cc = float(cc_d);
  AricRecord r = a;
  r.E = clampZero(mix(a.E, ca, b.E, cb, c.E, cc));
  for (int k = 0; k < kAricAxes; ++k) {
    r.G1[k] = mix(a.G1[k], ca, b.G1[k], cb, c.G1[k], cc);
    r.G2[k] = mix(a.G2[k], ca, b.G2[k], cb, c.G2[k], cc);
    r.Grot1[k] = mix(a.Grot1[k], ca, b.Grot1[k], cb, c.Grot1[k], cc);
    r.Grot2[k] = mix(a.Grot2[k], ca, b.Grot2[k], cb, c.Grot2[k], cc);
    r.len[k] = std::max(kTemporalMinLength, ca * a.len[k] + cb * b.len[k] + cc * c.len[k]);
  }
  r.E_stderr_lux = std::max({a.E_stderr_lux, b.E_stderr_lux, c.E_stderr_lux});
  return r;
}

double temporalIrradianceError(const AricRecord& predicted, const AricRecord& direct) {
  const double yp = photometric(predicted.E), yd = photometric(direct.E);
  if (yd == 0 && yp == 0) return 0;
  return std::fabs(yp - yd) / std::max(std::fabs(yd), 1e-30);
}

}  // namespace smokevis
