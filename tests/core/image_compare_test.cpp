#include "core/image_compare.h"

#include <gtest/gtest.h>

#include "core/error.h"

using namespace smokevis;

TEST(ImageCompare, IdenticalImagesHaveZeroError) {
  Image a(4, 4);
  for (auto& p : a.pixels) p = Spectrum(0.01f);
  const auto c = compareImages(a, a);
  EXPECT_EQ(c.luminance.rel_rmse, 0.0);
  EXPECT_EQ(c.luminance.fraction_over[0], 0.0);
  EXPECT_EQ(c.bands[20].max_abs_error, 0.0);
}

TEST(ImageCompare, KnownErrors) {
  // Reference 1 everywhere; test 1.02 on half the pixels, 1.2 on a quarter, 1 elsewhere.
  std::vector<float> r(8, 1.0f), x = {1.02f, 1.02f, 1.02f, 1.02f, 1.2f, 1.2f, 1.0f, 1.0f};
  const ErrorStats s = compareValues(x, r);
  EXPECT_NEAR(s.rel_rmse, std::sqrt((4 * 0.0004 + 2 * 0.04) / 8.0), 1e-6);
  EXPECT_NEAR(s.mean_rel_error, (4 * 0.02 + 2 * 0.2) / 8.0, 1e-6);
  EXPECT_NEAR(s.max_abs_error, 0.2, 1e-6);
  EXPECT_DOUBLE_EQ(s.fraction_over[0], 6.0 / 8);
  EXPECT_DOUBLE_EQ(s.fraction_over[1], 2.0 / 8);
  EXPECT_DOUBLE_EQ(s.fraction_over[2], 2.0 / 8);
}

TEST(ImageCompare, ScaledImageRelativeErrorPerBandAndLuminance) {
  Image a(3, 2), b(3, 2);
  for (size_t i = 0; i < a.pixels.size(); ++i) {
    b.pixels[i] = Spectrum(0.5f + 0.1f * float(i));
    a.pixels[i] = b.pixels[i] * 1.05f;
  }
  const auto c = compareImages(a, b);
  EXPECT_NEAR(c.luminance.rel_rmse, 0.05, 1e-5);
  EXPECT_NEAR(c.bands[0].mean_rel_error, 0.05, 1e-5);
  EXPECT_NEAR(luminanceRelRMSE(a, b), 0.05, 1e-5);
  EXPECT_EQ(toJson(c)["bands"].size(), size_t(kSpectrumBands));
}

TEST(ImageCompare, SizeMismatchIsAnInputError) {
  EXPECT_THROW(compareImages(Image(2, 2), Image(3, 2), "a.exr", "b.exr"), InputError);
}

TEST(ImageCompare, NonFinitePixelsCount) {
  std::vector<float> r(4, 1.0f), x = {1, NAN, 1, INFINITY};
  const ErrorStats s = compareValues(x, r);
  EXPECT_EQ(s.nonfinite, 2u);
  EXPECT_DOUBLE_EQ(s.fraction_over[2], 0.5);
}

TEST(ImageCompare, MaskedRelRmseAndBiasSkipTheMaskedPixels) {
  // Pixel 0 is 10x too bright but masked; the others are 2 % too dark.
  Image a(2, 2), b(2, 2);
  for (size_t i = 0; i < b.pixels.size(); ++i) {
    b.pixels[i] = Spectrum(1.0f);
    a.pixels[i] = Spectrum(i == 0 ? 10.0f : 0.98f);
  }
  const std::vector<uint8_t> skip = {1, 0, 0, 0};
  EXPECT_NEAR(luminanceRelRMSE(a, b, skip), 0.02, 1e-5);
  EXPECT_NEAR(luminanceBias(a, b, skip), -0.02, 1e-5);
  EXPECT_GT(luminanceRelRMSE(a, b, {0, 0, 0, 0}), 4.0);  // unmasked, pixel 0 dominates
}
