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

// Shared by the payload adapters: ca a + cb b + cc c per band, and |yp - yd| / |yd| (0 when both are 0).
Spectrum temporalMix(const Spectrum& a, float ca, const Spectrum& b, float cb, const Spectrum& c, float cc);
double temporalRelativeError(double predicted, double direct);

}  // namespace smokevis
