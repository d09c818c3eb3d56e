// Volume ARIC records as spatio-temporal payloads (cache/temporal_volume_record.h): a carried
// primary record keeps R_start's zone shape and scales its gradients to the fluence at t, only where
// the fluence moved within the tolerance.
#include "cache/temporal_volume_record.h"

#include <gtest/gtest.h>

namespace smokevis {
namespace {

VolumeRecord record(float phi, float len, float g) {
  VolumeRecord R;
  R.p = {1, 2, 3};
  R.phi = Spectrum(phi);
  for (int k = 0; k < kVolumeAxes; ++k) {
    R.len[k] = len * float(k + 1);
    R.G1[k] = Spectrum(g * float(k));
    R.G2[k] = Spectrum(-g);
  }
  return R;
}

TEST(TemporalVolumeRecord, CarriedRecordKeepsTheZoneAndScalesTheGradients) {
  VolumeRecord start = record(4, 0.5f, 2);
  start.phi[0] = 0;  // a black band: its gradients are kept as they are
  start.G1[3][0] = 0.5f;
  VolumeRecord value_only = record(3.9f, 0.1f, 0);
  value_only.phi[0] = 1;
  value_only.phi_stderr_rel = 0.02f;
  VolumeRecord c;
  ASSERT_TRUE(temporalCarry(start, value_only, 0.05, &c));
  EXPECT_EQ(c.phi[7], 3.9f);
  EXPECT_EQ(c.phi[0], 1.0f);
  EXPECT_EQ(c.phi_stderr_rel, 0.02f);
  for (int k = 0; k < kVolumeAxes; ++k) {
    EXPECT_EQ(c.len[k], start.len[k]);
    EXPECT_NEAR(c.G1[k][7], 2 * float(k) * 0.975f, 1e-5f);
    EXPECT_NEAR(c.G2[k][7], -2 * 0.975f, 1e-5f);
  }
  EXPECT_EQ(c.G1[3][0], 0.5f);
  EXPECT_EQ(c.p.y, start.p.y);
  EXPECT_TRUE(c.isFinite());
  VolumeRecord untouched = record(9, 9, 9);
  EXPECT_FALSE(temporalCarry(start, record(3, 0.5f, 2), 0.05, &untouched)) << "25 % change, 5 % tolerance";
  EXPECT_EQ(untouched.phi[0], 9.0f);
}

}  // namespace
}  // namespace smokevis
