#include "cache/temporal_volume_record.h"

#include <algorithm>
#include <cmath>

namespace smokevis {

Spectrum temporalMix(const Spectrum& a, float ca, const Spectrum& b, float cb, const Spectrum& c, float cc) {
  Spectrum r;
  for (int i = 0; i < kSpectrumBands; ++i) r[i] = ca * a[i] + cb * b[i] + cc * c[i];
  return r;
}

double temporalRelativeError(double yp, double yd) {
  if (yd == 0 && yp == 0) return 0;
  return std::fabs(yp - yd) / std::max(std::fabs(yd), 1e-30);
}

Spectrum temporalScale(const Spectrum& a, const Spectrum& b) {
  Spectrum r;
  for (int i = 0; i < kSpectrumBands; ++i) r[i] = a[i] > 0 ? b[i] / a[i] : 1.0f;
  return r;
}

VolumeRecord TemporalTraits<VolumeRecord>::combine(const VolumeRecord& a, double ca_d, const VolumeRecord& b,
                                                   double cb_d, const VolumeRecord& c, double cc_d) {
  const float ca = float(ca_d), cb = float(cb_d), cc = float(cc_d);
  VolumeRecord r = a;
  r.phi = clampZero(temporalMix(a.phi, ca, b.phi, cb, c.phi, cc));
  for (int k = 0; k < kVolumeAxes; ++k) {
    r.G1[k] = temporalMix(a.G1[k], ca, b.G1[k], cb, c.G1[k], cc);
    r.G2[k] = temporalMix(a.G2[k], ca, b.G2[k], cb, c.G2[k], cc);
    r.len[k] = std::max(kTemporalMinLength, ca * a.len[k] + cb * b.len[k] + cc * c.len[k]);
  }
  r.phi_stderr_rel = std::max({a.phi_stderr_rel, b.phi_stderr_rel, c.phi_stderr_rel});
  return r;
}

double temporalFluenceError(const VolumeRecord& predicted, const VolumeRecord& direct) {
  return temporalRelativeError(photometric(predicted.phi), photometric(direct.phi));
}

bool temporalCarry(const VolumeRecord& r_start, const VolumeRecord& value_at_t, double tolerance, VolumeRecord* out) {
  if (!(temporalFluenceError(r_start, value_at_t) <= tolerance)) return false;
  const Spectrum s = temporalScale(r_start.phi, value_at_t.phi);
  VolumeRecord r = r_start;
  r.phi = value_at_t.phi;
  r.phi_stderr_rel = value_at_t.phi_stderr_rel;
  for (int k = 0; k < kVolumeAxes; ++k) {
    r.G1[k] = r.G1[k] * s;
    r.G2[k] = r.G2[k] * s;
  }
  *out = r;
  return true;
}

}  // namespace smokevis
