#include "core/ies.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/error.h"

using namespace smokevis;

namespace {

const double kPiD = 3.14159265358979323846;

std::string fixture(const std::string& name) { return std::string(SMOKEVIS_SOURCE_DIR) + "/tests/data/ies/" + name; }

// Direction in the luminaire frame for (gamma, C): -z is the nadir, C = 0 along +x, C = 90 along +y.
Vec3 dirFor(double gamma_deg, double c_deg) {
  const double g = gamma_deg * kPiD / 180, c = c_deg * kPiD / 180;
  return Vec3(float(std::sin(g) * std::cos(c)), float(std::sin(g) * std::sin(c)), float(-std::cos(g)));
}

std::string writeTemp(const std::string& name, const std::string& text) {
  const std::string p = testing::TempDir() + "/" + name;
  std::ofstream(p) << text;
  return p;
}

// Expects loadIes(path) to throw naming the file and `field`, with `what` in the message.
void expectIesError(const std::string& path, const std::string& field, const std::string& what) {
  try {
    loadIes(path);
    FAIL() << "no error for " << path;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

}  // namespace

// tests/data/ies/asymmetric.ies, candela multiplier 2, gamma = 0, 45, 90; C = 0, 90, 180, 270, 360:
//   C=0: 100 80 20 | C=90: 100 150 40 | C=180: 100 120 10 | C=270: 100 60 5 | C=360: 100 80 20
// Expected values below are computed by hand (bilinear in gamma and C, times 2).
TEST(Ies, AsymmetricFileMatchesHandComputedIntensities) {
  auto p = loadIes(fixture("asymmetric.ies"));
  ASSERT_EQ(p->vertical_deg.size(), 3u);
  ASSERT_EQ(p->horizontal_deg.size(), 5u);
  EXPECT_DOUBLE_EQ(p->lumens_per_lamp, -1);
  // tabulated points
  EXPECT_NEAR(p->candelaAt(0, 0), 200, 1e-9);
  EXPECT_NEAR(p->candelaAt(45, 90), 300, 1e-9);
  EXPECT_NEAR(p->candelaAt(45, 180), 240, 1e-9);
  EXPECT_NEAR(p->candelaAt(45, 270), 120, 1e-9);
  EXPECT_NEAR(p->candelaAt(90, 180), 20, 1e-9);
  // interpolated in gamma: (100 + 80) / 2 * 2
  EXPECT_NEAR(p->candelaAt(22.5, 0), 180, 1e-9);
  // interpolated in C: (80 + 150) / 2 * 2
  EXPECT_NEAR(p->candelaAt(45, 45), 230, 1e-9);
  // both: C=90 at 67.5 -> 95, C=180 at 67.5 -> 65, halfway -> 80, times 2
  EXPECT_NEAR(p->candelaAt(67.5, 135), 160, 1e-9);
  // gamma 30, C 300: C=270 -> 100 - 40*(2/3) = 73.333, C=360 -> 100 - 20*(2/3) = 86.667;
  // weights 2/3, 1/3 -> 77.778, times 2 = 155.556
  EXPECT_NEAR(p->candelaAt(30, 300), 2 * ((100 - 40 * 2.0 / 3) * 2.0 / 3 + (100 - 20 * 2.0 / 3) / 3), 1e-9);
  EXPECT_NEAR(p->candelaAt(30, 300), 155.5555556, 1e-6);
  // negative and > 360 C wrap around
  EXPECT_NEAR(p->candelaAt(45, -90), 120, 1e-9);
  EXPECT_NEAR(p->candelaAt(45, 450), 300, 1e-9);
  // above the last vertical angle (upper hemisphere not in the file): no light
  EXPECT_EQ(p->candelaAt(120, 0), 0.0);
  EXPECT_DOUBLE_EQ(p->maxCandela(), 300);
}

TEST(Ies, DirectionConventionNadirIsMinusZAndC0IsPlusX) {
  auto p = loadIes(fixture("asymmetric.ies"));
  EXPECT_NEAR(p->candelaAt(Vec3(0, 0, -1)), 200, 1e-6);
  EXPECT_NEAR(p->candelaAt(Vec3(0, 0.7071068f, -0.7071068f)), 300, 1e-3);   // gamma 45, C 90 (+y)
  EXPECT_NEAR(p->candelaAt(Vec3(0, -0.7071068f, -0.7071068f)), 120, 1e-3);  // gamma 45, C 270 (-y)
  EXPECT_NEAR(p->candelaAt(Vec3(-2, 0, 0)), 20, 1e-3);                       // gamma 90, C 180, unnormalised
  EXPECT_NEAR(p->candelaAt(dirFor(67.5, 135)), 160, 1e-3);
  EXPECT_EQ(p->candelaAt(Vec3(0, 0, 1)), 0.0);  // zenith
}

TEST(Ies, IsotropicTotalLumensIsFourPiI) {
  auto p = loadIes(fixture("isotropic.ies"));  // 250 cd x multiplier 0.5 x ballast factor 2
  EXPECT_NEAR(p->candelaAt(0, 0), 250, 1e-9);
  EXPECT_NEAR(p->candelaAt(dirFor(133, 77)), 250, 1e-6);
  EXPECT_NEAR(p->total_lumens, 4 * kPiD * 250, 1e-9 * 4 * kPiD * 250);
}

TEST(Ies, TotalLumensIntegratesOverC) {
  // I depends on C only: 100, 200, 300, 200, 100 at C = 0, 90, 180, 270, 360 (linear between).
  // Phi = int sin(g) dg * int I(C) dC = 2 * (pi/2) * (150 + 250 + 250 + 150) = 800 pi.
  auto p = loadIes(fixture("c_only_profile.ies"));
  EXPECT_NEAR(p->total_lumens, 800 * kPiD, 1e-9 * 800 * kPiD);
}

TEST(Ies, TotalLumensOfCosineDistributionIsPiI0) {
  std::string text = "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 91 1 1 2 0 0 0\n1 1 0\n";
  for (int i = 0; i <= 90; ++i) text += std::to_string(i) + " ";
  text += "\n0\n";
  for (int i = 0; i <= 90; ++i) text += std::to_string(1000 * std::cos(i * kPiD / 180)) + " ";
  auto p = loadIes(writeTemp("cosine.ies", text + "\n"));
  EXPECT_NEAR(p->total_lumens, kPiD * 1000, 1e-4 * kPiD * 1000);  // only piecewise-linear error
}

TEST(Ies, QuadrantSymmetry) {
  auto p = loadIes(fixture("quadrant.ies"));  // C=0: 100 60 0, C=90: 100 90 0 at gamma 0 45 90
  EXPECT_DOUBLE_EQ(p->lumens_per_lamp, 1000);
  EXPECT_NEAR(p->candelaAt(45, 45), 75, 1e-9);
  EXPECT_NEAR(p->candelaAt(45, 135), 75, 1e-9);
  EXPECT_NEAR(p->candelaAt(45, 270), 90, 1e-9);
  EXPECT_NEAR(p->candelaAt(45, 180), 60, 1e-9);
  EXPECT_NEAR(p->candelaAt(45, 200), 60 + 30 * 20.0 / 90.0, 1e-9);  // 200 -> 160 -> 20
}

TEST(Ies, BilateralSymmetry) {
  auto p = loadIes(fixture("bilateral.ies"));  // gamma 0, 90; C=0: 100 10, C=90: 100 20, C=180: 100 30
  EXPECT_NEAR(p->candelaAt(90, 270), 20, 1e-9);
  EXPECT_NEAR(p->candelaAt(90, 225), 25, 1e-9);
  EXPECT_NEAR(p->candelaAt(45, 0), 55, 1e-9);
  EXPECT_EQ(p->candelaAt(91, 0), 0.0);
}

TEST(Ies, BilateralAbout90To270Plane) {
  // C = 90, 180, 270 (LM-63-2002: symmetric about the 90-270 plane, so C -> 180 - C), gamma 0, 90.
  auto p = loadIes(writeTemp("b90.ies", "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 2 3 1 2 0 0 0\n1 1 0\n0 90\n90 180 270\n"
                                        "50 10\n50 20\n50 40\n"));
  EXPECT_NEAR(p->candelaAt(90, 0), 20, 1e-9);     // -> 180
  EXPECT_NEAR(p->candelaAt(90, 45), 15, 1e-9);    // -> 135
  EXPECT_NEAR(p->candelaAt(90, 300), 20 + 20 * 60.0 / 90, 1e-9);  // -> 240
  EXPECT_NEAR(p->candelaAt(90, 225), 30, 1e-9);   // tabulated range
  // Phi = 2 x int over C in [90, 270] of the bilinear interpolant; per C plane
  // int_0^{pi/2} (I0 (1 - 2g/pi) + I1 2g/pi) sin g dg = I0 (1 - 2/pi) + I1 (2/pi).
  auto plane = [](double i0, double i1) { return i0 * (1 - 2 / kPiD) + i1 * 2 / kPiD; };
  const double expected = 2 * (kPiD / 4) * (plane(50, 10) + 2 * plane(50, 20) + plane(50, 40));
  EXPECT_NEAR(p->total_lumens, expected, 1e-9 * expected);
}

TEST(Ies, RotationallySymmetricSingleC) {
  auto p = loadIes(fixture("isotropic.ies"));
  EXPECT_EQ(p->horizontal_deg.size(), 1u);
  EXPECT_NEAR(p->candelaAt(60, 123), p->candelaAt(60, 0), 1e-12);
}

TEST(Ies, MalformedFilesNameTheField) {
  const std::string head = "IESNA:LM-63-2002\n[TEST] x\n";
  expectIesError(writeTemp("tilt.ies", head + "TILT=INCLUDE\n1\n"), "TILT (line 3)", "only TILT=NONE");
  expectIesError(writeTemp("notilt.ies", head + "1 -1 1 2 1 1 2 0 0 0\n"), "TILT", "no TILT= line");
  expectIesError(writeTemp("nv.ies", head + "TILT=NONE\n1 -1 1 x 1 1 2 0 0 0\n1 1 0\n"), "number of vertical angles",
                 "got 'x'");
  expectIesError(writeTemp("nv1.ies", head + "TILT=NONE\n1 -1 1 1 1 1 2 0 0 0\n1 1 0\n0\n0\n5\n"),
                 "number of vertical angles", "integer >= 2");
  expectIesError(writeTemp("type.ies", head + "TILT=NONE\n1 -1 1 2 1 2 2 0 0 0\n1 1 0\n0 90\n0\n1 1\n"),
                 "photometric type", "type B");
  expectIesError(writeTemp("mult.ies", head + "TILT=NONE\n1 -1 0 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 1\n"),
                 "candela multiplier", "positive");
  expectIesError(writeTemp("short.ies", head + "TILT=NONE\n1 -1 1 2 2 1 2 0 0 0\n1 1 0\n0 90\n0 90\n1 1 1\n"),
                 "candela values", "expected 4 values");
  expectIesError(writeTemp("neg.ies", head + "TILT=NONE\n1 -1 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 -1\n"),
                 "candela value at C=0, gamma=90", ">= 0");
  expectIesError(writeTemp("order.ies", head + "TILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 0\n0 90 45\n0\n1 1 1\n"),
                 "vertical angle 3", "increase");
  expectIesError(writeTemp("hrange.ies", head + "TILT=NONE\n1 -1 1 2 2 1 2 0 0 0\n1 1 0\n0 90\n0 45\n1 1 1 1\n"),
                 "horizontal angles", "0..90");
  expectIesError(writeTemp("extra.ies", head + "TILT=NONE\n1 -1 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 1 7\n"),
                 "candela values", "unexpected");
  expectIesError(testing::TempDir() + "/does_not_exist.ies", "", "cannot open");
}
