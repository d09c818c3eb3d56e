// Surface ARIC records as spatio-temporal payloads (cache/temporal_aric_record.h): the quadratic
// model applies to E, every gradient and every axis length, passes through its three nodes, keeps E
// non-negative and lengths positive, and the photometric error is relative to the direct value.
#include "cache/temporal_aric_record.h"

#include <gtest/gtest.h>

namespace smokevis {
namespace {

AricRecord record(float e, float len, float g) {
  AricRecord R;
  R.p = {1, 2, 3};
  R.n = {0, 0, 1};
  R.u = {1, 0, 0};
  R.v = {0, 1, 0};
  R.E = Spectrum(e);
  for (int k = 0; k < kAricAxes; ++k) {
    R.len[k] = len * float(k + 1);
    R.G1[k] = Spectrum(g * float(k));
    R.G2[k] = Spectrum(-g);
    R.Grot1[k] = Spectrum(2 * g);
    R.Grot2[k] = Spectrum(g * g);
  }
  return R;
}

TEST(TemporalAricRecord, QuadraticThroughTheThreePrimaryRecords) {
  // q(t) = 1 + t + t^2 at t = 0, 1, 2 -> 1, 3, 7; at t = 1.5: 4.75 for every stored quantity.
  TemporalRecord<AricRecord> r;
  r.t_s = 0;
  r.t_m = 1;
  r.t_e = 2;
  r.r_s = record(1, 1, 1);
  r.r_m = record(3, 3, 3);
  r.r_e = record(7, 7, 7);
  const AricRecord a = r.at(1.5);
  EXPECT_NEAR(a.E[0], 4.75f, 1e-5f);
  EXPECT_NEAR(a.E[40], 4.75f, 1e-5f);
  for (int k = 0; k < kAricAxes; ++k) {
    EXPECT_NEAR(a.len[k], 4.75f * float(k + 1), 1e-4f);
    EXPECT_NEAR(a.G1[k][7], 4.75f * float(k), 1e-4f);
    EXPECT_NEAR(a.G2[k][7], -4.75f, 1e-4f);
    EXPECT_NEAR(a.Grot1[k][7], 9.5f, 1e-4f);
  }
  // The quadratic of g^2 is not g(t)^2: Grot2 follows its own nodes 1, 9, 49.
  EXPECT_NEAR(a.Grot2[0][0], 1 * -0.125f + 9 * 0.75f + 49 * 0.375f, 1e-4f);
  EXPECT_EQ(a.p.z, r.r_s.p.z);
  EXPECT_EQ(a.n.z, r.r_s.n.z);
  EXPECT_EQ(r.at(0).E[0], 1.0f);
  EXPECT_EQ(r.at(2).E[0], 7.0f);
}

TEST(TemporalAricRecord, CombinationKeepsIrradianceNonNegativeAndLengthsPositive) {
  // Weights 1, -3, 1 (an extrapolated quadratic) give 1 - 15 + 1 < 0 for E and the lengths.
  const AricRecord a = TemporalTraits<AricRecord>::combine(record(1, 1, 0), 1.0, record(5, 5, 0), -3.0,
                                                            record(1, 1, 0), 1.0);
  EXPECT_EQ(a.E[0], 0.0f);
  for (float l : a.len) EXPECT_GE(l, kTemporalMinLength);
  EXPECT_TRUE(a.isFinite());
}

TEST(TemporalAricRecord, PhotometricErrorIsRelativeToTheDirectValue) {
  EXPECT_NEAR(temporalIrradianceError(record(1.1f, 1, 0), record(1, 1, 0)), 0.1, 1e-5);
  EXPECT_NEAR(temporalIrradianceError(record(0.9f, 1, 0), record(1, 1, 0)), 0.1, 1e-5);
  EXPECT_EQ(temporalIrradianceError(record(0, 1, 0), record(0, 1, 0)), 0.0);
  EXPECT_GT(temporalIrradianceError(record(1, 1, 0), record(0, 1, 0)), 1e6);
}

// A carried primary record (docs/method.md "Carried primary records"): where the irradiance at t is
// within the tolerance of R_start's, R_start's zone with the value at t and the gradients scaled by
// the same factor; where it moved more, no record (the caller evaluates it in full).
TEST(TemporalAricRecord, CarriedRecordKeepsTheZoneAndScalesTheGradients) {
  const AricRecord start = record(2, 1, 1);
  AricRecord value_only = record(2.1f, 0.3f, 0);  // what a value-only evaluation gives: E, no zone
  value_only.E_stderr_lux = 0.25f;
  AricRecord c;
  ASSERT_TRUE(temporalCarry(start, value_only, 0.05, &c));
  EXPECT_EQ(c.E[3], 2.1f);
  EXPECT_EQ(c.E_stderr_lux, 0.25f);
  for (int k = 0; k < kAricAxes; ++k) {
    EXPECT_EQ(c.len[k], start.len[k]);
    EXPECT_NEAR(c.G1[k][5], 1.05f * float(k), 1e-5f);
    EXPECT_NEAR(c.G2[k][5], -1.05f, 1e-5f);
    EXPECT_NEAR(c.Grot1[k][5], 2.1f, 1e-5f);
    EXPECT_NEAR(c.Grot2[k][5], 1.05f, 1e-5f);
  }
  EXPECT_EQ(c.p.x, start.p.x);
  EXPECT_EQ(c.n.z, start.n.z);
  AricRecord untouched = record(9, 9, 9);
  EXPECT_FALSE(temporalCarry(start, record(2.3f, 1, 0), 0.05, &untouched)) << "13 % change, 5 % tolerance";
  EXPECT_EQ(untouched.E[0], 9.0f);
  EXPECT_TRUE(temporalCarry(record(0, 1, 1), record(0, 1, 0), 0.05, &c)) << "black stays black";
  EXPECT_TRUE(c.isFinite());
}

}  // namespace
}  // namespace smokevis
