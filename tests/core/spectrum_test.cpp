#include "core/spectrum.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "core/error.h"

using namespace smokevis;

TEST(Spectrum, HasFortyOneBandsFrom380To780) {
  EXPECT_EQ(kSpectrumBands, 41);
  EXPECT_FLOAT_EQ(bandCenter(0), 380.0f);
  EXPECT_FLOAT_EQ(bandCenter(40), 780.0f);
}

// exp (core/spectrum.cpp, a polynomial instead of libm's expf): within 2 ulp of std::exp over the
// range transmittances use, exact at 0, 0 / inf / NaN at the ends.
TEST(Spectrum, ExpMatchesStdExpWithinTwoUlp) {
  double worst = 0;
  for (int j = 0; j < 4000; ++j) {
    Spectrum x;
    for (int i = 0; i < kSpectrumBands; ++i) x[i] = -86.5f + 175.0f * float(j * kSpectrumBands + i) / (4000.0f * kSpectrumBands);
    const Spectrum y = exp(x);
    for (int i = 0; i < kSpectrumBands; ++i) {
      const float e = std::exp(x[i]);
      ASSERT_TRUE(std::isfinite(y[i])) << x[i];
      const double ulp = std::nextafter(e, std::numeric_limits<float>::infinity()) - e;
      worst = std::max(worst, std::fabs(double(y[i]) - double(e)) / ulp);
    }
  }
  std::printf("largest error %.2f ulp\n", worst);
  EXPECT_LE(worst, 2.0);
  Spectrum s(0.0f);
  s[1] = -1e-30f;
  s[2] = -200.0f;
  s[3] = 200.0f;
  s[4] = std::nanf("");
  s[5] = -std::numeric_limits<float>::infinity();
  s[6] = 88.7f;
  s[7] = -1.0f;
  const Spectrum y = exp(s);
  EXPECT_EQ(y[0], 1.0f);
  EXPECT_EQ(y[1], 1.0f);
  EXPECT_EQ(y[2], 0.0f);
  EXPECT_EQ(y[3], std::numeric_limits<float>::infinity());
  EXPECT_TRUE(std::isnan(y[4]));
  EXPECT_EQ(y[5], 0.0f);
  EXPECT_TRUE(std::isfinite(y[6]));
  EXPECT_NEAR(y[6], std::exp(88.7f), 2e-7 * std::exp(88.7f));
  EXPECT_NEAR(y[7], 0.36787944f, 1e-7);
}

TEST(Spectrum, VectorArithmetic) {
  Spectrum a(2.0f), b(3.0f);
  EXPECT_FLOAT_EQ((a * b)[7], 6.0f);
  EXPECT_FLOAT_EQ((a + b)[40], 5.0f);
  EXPECT_FLOAT_EQ((b / a)[0], 1.5f);
  EXPECT_FLOAT_EQ((a * 0.5f).sum(), 41.0f);
}

TEST(Photometry, D65WhitePointWithinTenthOfPercent) {
  const XYZ c = toXYZ(illuminantD65());
  const double x = c.x / (c.x + c.y + c.z), y = c.y / (c.x + c.y + c.z);
  // CIE 15:2004 D65 chromaticity for the 2-degree observer: (0.31272, 0.32903).
  EXPECT_NEAR(x, 0.31272, 0.31272 * 1e-3);
  EXPECT_NEAR(y, 0.32903, 0.32903 * 1e-3);
}

TEST(Photometry, D65IsWhiteInLinearSRGB) {
  XYZ c = toXYZ(illuminantD65());
  const RGB rgb = xyzToLinearSRGB(c);
  EXPECT_NEAR(rgb.r / rgb.g, 1.0, 0.01);
  EXPECT_NEAR(rgb.b / rgb.g, 1.0, 0.01);
}

TEST(Photometry, OneWattAt555nmIs683Lumens) {
  // CIE 15:2004: K_m = 683 lm/W at 555 nm, where V = 1. The bound: within 0.5 %.
  const Spectrum s = monochromatic(555.0, 1.0);
  EXPECT_NEAR(photometric(s), 683.0, 683.0 * 0.005);
  // The line sits in one 10 nm band, whose radiant power stays within 1 % of the 1 W given.
  double watts = 0;
  for (int b = 0; b < kSpectrumBands; ++b) watts += s[b] * kLambdaStep;
  EXPECT_NEAR(watts, 1.0, 0.01);
  int nonzero = 0;
  for (int b = 0; b < kSpectrumBands; ++b) nonzero += s[b] > 0;
  EXPECT_EQ(nonzero, 1);
}

TEST(Photometry, LinesKeepTheirLuminousFluxAcrossTheSpectrum) {
  // 683 V(lambda) lm per W, V from the CIE 1931 table (5 nm nodes): 450 nm 0.038, 510 nm 0.503,
  // 600 nm 0.631, 650 nm 0.107 — on the steep flanks of V a band average would be far off.
  const double nm[] = {450, 510, 600, 650}, v[] = {0.038, 0.503, 0.631, 0.107};
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR(photometric(monochromatic(nm[i], 2.0)), 2.0 * 683.0 * v[i], 2.0 * 683.0 * v[i] * 0.005)
        << nm[i] << " nm";
  // Outside 380-780 nm there is no band to hold the line.
  EXPECT_EQ(photometric(monochromatic(300.0, 1.0)), 0.0);
}

TEST(Spectrum, TableIsBandAveragedNotPointSampled) {
  // A step at 385 nm: band 380 covers [375, 385] -> 0, band 390 covers [385, 395] -> 1.
  const Spectrum s = spectrumFromTable({380, 384.999, 385, 800}, {0, 0, 1, 1});
  EXPECT_NEAR(s[0], 0.0, 1e-3);
  EXPECT_NEAR(s[1], 1.0, 1e-3);
  // A ramp: the band average equals the value at the band centre.
  const Spectrum r = spectrumFromTable({300, 900}, {300, 900});
  EXPECT_NEAR(r[10], 480.0, 1e-3);
}

TEST(Spectrum, RgbUpsamplingIsBoundedAndExactForGreys) {
  const Spectrum w = reflectanceFromRGB(1, 1, 1), k = reflectanceFromRGB(0, 0, 0), g = reflectanceFromRGB(.5f, .5f, .5f);
  for (int i = 0; i < kSpectrumBands; ++i) {
    EXPECT_NEAR(w[i], 1.0f, 1e-6);
    EXPECT_NEAR(k[i], 0.0f, 1e-6);
    EXPECT_NEAR(g[i], 0.5f, 1e-6);
  }
  const Spectrum red = reflectanceFromRGB(0.9f, 0.1f, 0.05f);
  EXPECT_LE(red.maxValue(), 0.9f + 1e-6);
  EXPECT_GE(red.minValue(), 0.05f - 1e-6);
  const RGB c = xyzToLinearSRGB(toXYZ(red * illuminantD65()));
  EXPECT_GT(c.r, c.g);
  EXPECT_GT(c.r, c.b);
}

TEST(Spectrum, BlackbodyMatchesPlanckAtBandCentre) {
  // Planck at 2856 K, 560 nm: 2hc^2/l^5/(exp(hc/lkT)-1) per nm.
  const double h = 6.62607015e-34, c = 299792458.0, k = 1.380649e-23, l = 560e-9, T = 2856;
  const double B = 2 * h * c * c / std::pow(l, 5) / std::expm1(h * c / (l * k * T)) * 1e-9;
  EXPECT_NEAR(blackbody(T)[18], B, B * 1e-3);
  EXPECT_NEAR(illuminantA()[18], 100.0, 1e-3);
}

TEST(Spectrum, CsvErrorsNameTheFileAndColumn) {
  try {
    spectrumFromCsv(std::string(SMOKEVIS_DATA_DIR) + "/cornell-box/reflectance_4nm.csv", "blue");
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("reflectance_4nm.csv"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("blue"), std::string::npos);
  }
  const Spectrum white = spectrumFromCsv(std::string(SMOKEVIS_DATA_DIR) + "/cornell-box/reflectance_4nm.csv", "white");
  EXPECT_GT(white[20], 0.5f);
  EXPECT_LT(white[20], 0.9f);
}
