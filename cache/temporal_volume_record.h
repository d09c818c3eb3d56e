#pragma once
// Volume ARIC records (cache/volume_record.h) as spatio-temporal payloads (METHOD.md 4.3): the
// quadratic temporal model applies to the fluence phi, to both gradients G1_k, G2_k of the 18 axes
// and to the axis lengths d_k (the zone shape). The position x_R is that of R_start (a record does
// not move). After the combination, phi is clamped >= 0 per band and the lengths to
// >= kTemporalMinLength (a quadratic through positive values can dip below zero between them).
#include "cache/temporal_record.h"
#include "cache/volume_record.h"

namespace smokevis {

constexpr float kTemporalMinLength = 1e-4f;  // m

template <>
struct TemporalTraits<VolumeRecord> {
  static VolumeRecord combine(const VolumeRecord& a, double ca, const VolumeRecord& b, double cb,
                              const VolumeRecord& c, double cc);
};

// Relative photometric error of the fluence at x_R, |Y(pred) - Y(direct)| / Y(direct), the temporal
// counterpart of the spatial rho test (0 when both are black).
double temporalFluenceError(const VolumeRecord& predicted, const VolumeRecord& direct);

// R_start carried to another instant t of its lifetime instead of a full evaluation there ([choice]
// docs/method.md "Carried primary records"): when the fluence at x_R evaluated at t (`value_at_t`,
// a value-only evaluation: phi only) differs from R_start's by at most `tolerance` (relative,
// photometric, as temporalFluenceError), *out = R_start with phi(t), its gradients scaled per band
// by phi(t) / phi(T_s) (the same relative variation around x_R) and its zone shape; true. Otherwise
// false, *out untouched (the caller evaluates the record in full).
bool temporalCarry(const VolumeRecord& r_start, const VolumeRecord& value_at_t, double tolerance, VolumeRecord* out);

// Shared by the payload adapters: ca a + cb b + cc c per band, and |yp - yd| / |yd| (0 when both are 0).
Spectrum temporalMix(const Spectrum& a, float ca, const Spectrum& b, float cb, const Spectrum& c, float cc);
double temporalRelativeError(double predicted, double direct);
// Per band b/a (1 where a is 0): the factor temporalCarry scales the gradients by.
Spectrum temporalScale(const Spectrum& a, const Spectrum& b);

}  // namespace smokevis
