#include "core/film.h"

#include <gtest/gtest.h>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfStringAttribute.h>

#include <filesystem>

#include "core/error.h"

using namespace smokevis;

namespace {
std::string tmpPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("smokevis_film_test_" + name)).string();
}
Image gradient(int w, int h) {
  Image img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int b = 0; b < kSpectrumBands; ++b) img.at(x, y)[b] = 0.001f * float(1 + x + 3 * y) * float(1 + b % 5);
  return img;
}
}  // namespace

TEST(Film, ChannelNamesFollowJcgt2021) {
  EXPECT_EQ(spectralChannelName(0), "S0.380,000000nm");
  EXPECT_EQ(spectralChannelName(17), "S0.550,000000nm");
  EXPECT_EQ(spectralChannelName(40), "S0.780,000000nm");
}

TEST(Film, SpectralExrRoundTripWithLayoutAttributesAndLuminance) {
  const Image img = gradient(7, 5);
  const std::string path = tmpPath("rt.exr");
  writeSpectralExr(img, path);
  const Image back = readSpectralExr(path);
  ASSERT_EQ(back.width, 7);
  ASSERT_EQ(back.height, 5);
  for (size_t i = 0; i < img.pixels.size(); ++i) EXPECT_TRUE(back.pixels[i] == img.pixels[i]) << i;
  Imf::InputFile f(path.c_str());
  const auto* ver = f.header().findTypedAttribute<Imf::StringAttribute>("spectralLayoutVersion");
  const auto* units = f.header().findTypedAttribute<Imf::StringAttribute>("emissiveUnits");
  ASSERT_TRUE(ver && units);
  EXPECT_EQ(ver->value(), "1.0");
  EXPECT_EQ(units->value(), "W.m^-2.sr^-1");
  for (const char* c : {"Y", "R", "G", "B", "S0.380,000000nm", "S0.780,000000nm"})
    EXPECT_TRUE(f.header().channels().findChannel(c)) << c;
  // Y holds the luminance in cd/m^2.
  std::vector<float> Y(35);
  Imf::FrameBuffer fb;
  fb.insert("Y", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(Y.data()), sizeof(float), sizeof(float) * 7));
  f.setFrameBuffer(fb);
  f.readPixels(0, 4);
  const auto lum = luminanceOf(img);
  for (int i = 0; i < 35; ++i) EXPECT_NEAR(Y[i], lum[i], 1e-6 * lum[i]);
  std::filesystem::remove(path);
}

TEST(Film, ReadErrorsNameTheFile) {
  EXPECT_THROW(readSpectralExr("/nonexistent/x.exr"), InputError);
  const std::string bad = tmpPath("bad.exr");
  { FILE* f = std::fopen(bad.c_str(), "w"); std::fputs("not an exr", f); std::fclose(f); }
  try {
    readSpectralExr(bad);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos);
  }
  std::filesystem::remove(bad);
}

TEST(Film, PngPreviewWithAndWithoutExposure) {
  const Image img = gradient(8, 4);
  const std::string a = tmpPath("a.png"), b = tmpPath("b.png");
  writePng(img, a, NAN);
  writePng(img, b, 2.0f);
  EXPECT_GT(std::filesystem::file_size(a), 50u);
  EXPECT_GT(std::filesystem::file_size(b), 50u);
  EXPECT_GT(autoExposureScale(img), 0.0f);
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}
