#include "cache/temporal_aric_record.h"

#include <algorithm>
#include <cmath>

namespace smokevis {

AricRecord TemporalTraits<AricRecord>::combine(const AricRecord& a, double ca_d, const AricRecord& b, double cb_d,
                                               const AricRecord& c, double cc_d) {
  const float ca = float(ca_d), cb = float(cb_d), cc = float(cc_d);
  AricRecord r = a;
  r.E = clampZero(temporalMix(a.E, ca, b.E, cb, c.E, cc));
  for (int k = 0; k < kAricAxes; ++k) {
    r.G1[k] = temporalMix(a.G1[k], ca, b.G1[k], cb, c.G1[k], cc);
    r.G2[k] = temporalMix(a.G2[k], ca, b.G2[k], cb, c.G2[k], cc);
    r.Grot1[k] = temporalMix(a.Grot1[k], ca, b.Grot1[k], cb, c.Grot1[k], cc);
    r.Grot2[k] = temporalMix(a.Grot2[k], ca, b.Grot2[k], cb, c.Grot2[k], cc);
    r.len[k] = std::max(kTemporalMinLength, ca * a.len[k] + cb * b.len[k] + cc * c.len[k]);
  }
  r.E_stderr_lux = std::max({a.E_stderr_lux, b.E_stderr_lux, c.E_stderr_lux});
  return r;
}

double temporalIrradianceError(const AricRecord& predicted, const AricRecord& direct) {
  return temporalRelativeError(photometric(predicted.E), photometric(direct.E));
}

bool temporalCarry(const AricRecord& r_start, const AricRecord& value_at_t, double tolerance, AricRecord* out) {
  if (!(temporalIrradianceError(r_start, value_at_t) <= tolerance)) return false;
  const Spectrum s = temporalScale(r_start.E, value_at_t.E);
  AricRecord r = r_start;
  r.E = value_at_t.E;
  r.E_stderr_lux = value_at_t.E_stderr_lux;
  for (int k = 0; k < kAricAxes; ++k) {
    r.G1[k] = r.G1[k] * s;
    r.G2[k] = r.G2[k] * s;
    r.Grot1[k] = r.Grot1[k] * s;
    r.Grot2[k] = r.Grot2[k] * s;
  }
  *out = r;
  return true;
}

}  // namespace smokevis
