#pragma once
// Surface ARIC records (cache/aric_record.h) as spatio-temporal payloads (METHOD.md 4.3): the
// quadratic temporal model through R_start, R_mid, R_end applies to the irradiance E, to every
// translational (G1_k, G2_k) and rotational (Grot1_k, Grot2_k) gradient and to the 8 axis lengths
// d_k (the zone shape). Position, normal and tangent frame are those of R_start (geometry does not
// move). After the combination E is clamped >= 0 per band and the lengths to >= kTemporalMinLength
// (a quadratic through positive values can dip below zero between its nodes).
#include "cache/aric_record.h"
#include "cache/temporal_record.h"
#include "cache/temporal_volume_record.h"  // kTemporalMinLength

namespace smokevis {

template <>
struct TemporalTraits<AricRecord> {
  static AricRecord combine(const AricRecord& a, double ca, const AricRecord& b, double cb, const AricRecord& c,
                            double cc);
};

// Relative photometric error of the irradiance at x_R, |Y(pred) - Y(direct)| / Y(direct) (0 when both
// are black): the photometric lifetime test of a surface record.
double temporalIrradianceError(const AricRecord& predicted, const AricRecord& direct);

// R_start carried to another instant of its lifetime (as the volume temporalCarry): when the
// irradiance of `value_at_t` (a value-only evaluation at t) is within `tolerance` of R_start's,
// *out = R_start with E(t), every gradient scaled per band by E(t) / E(T_s), the zone shape kept.
bool temporalCarry(const AricRecord& r_start, const AricRecord& value_at_t, double tolerance, AricRecord* out);

}  // namespace smokevis
