// False-colour maps: the colormap and the legend are monotone in luminance, ticks sit where the log
// scale puts them, and labels are drawn.
#include "study/false_colour.h"

#include <cmath>

#include <gtest/gtest.h>

namespace smokevis {
namespace {

// Relative luminance of an 8-bit sRGB colour (IEC 61966-2-1 decoding, Rec. 709 weights).
double relLuminance(std::array<uint8_t, 3> c) {
  auto lin = [](uint8_t v) {
    const double s = v / 255.0;
    return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
  };
  return 0.2126 * lin(c[0]) + 0.7152 * lin(c[1]) + 0.0722 * lin(c[2]);
}

TEST(FalseColour, ColormapIsPerceptuallyOrdered) {
  double prev = -1;
  for (int i = 0; i <= 256; ++i) {
    const double y = relLuminance(falseColourMap(i / 256.0));
    EXPECT_GE(y, prev - 1e-3) << i;  // 8-bit rounding may tie
    prev = std::max(prev, y);
  }
  EXPECT_GT(relLuminance(falseColourMap(1.0)), 10 * relLuminance(falseColourMap(0.0)));
  EXPECT_EQ(falseColourMap(-3.0), falseColourMap(0.0));
  EXPECT_EQ(falseColourMap(7.0), falseColourMap(1.0));
}

TEST(FalseColour, LogScaleAndRange) {
  const LogRange r{0.1, 1000};
  EXPECT_DOUBLE_EQ(logScalePosition(0.1, r), 0.0);
  EXPECT_NEAR(logScalePosition(1.0, r), 0.25, 1e-12);
  EXPECT_NEAR(logScalePosition(100.0, r), 0.75, 1e-12);
  EXPECT_DOUBLE_EQ(logScalePosition(0.0, r), 0.0);
  EXPECT_DOUBLE_EQ(logScalePosition(NAN, r), 0.0);
  EXPECT_DOUBLE_EQ(logScalePosition(1e6, r), 1.0);

  std::vector<float> lum;
  for (int i = 0; i < 1000; ++i) lum.push_back(0.3f * std::pow(1.01f, float(i)));  // 0.3 .. ~6000
  lum.push_back(0.0f);
  lum.push_back(NAN);
  const LogRange a = autoLogRange(lum);
  EXPECT_DOUBLE_EQ(a.lo, 0.1);
  EXPECT_DOUBLE_EQ(a.hi, 10000.0);
  const LogRange e = autoLogRange(std::vector<float>(10, 0.0f));
  EXPECT_LT(e.lo, e.hi);
}

TEST(FalseColour, TicksAndLabels) {
  const auto t = legendTicks({0.01, 1000});
  ASSERT_EQ(t.size(), 6u);
  EXPECT_DOUBLE_EQ(t.front(), 0.01);
  EXPECT_DOUBLE_EQ(t.back(), 1000);
  const auto narrow = legendTicks({1, 10});  // one decade: 1, 2, 5, 10
  ASSERT_EQ(narrow.size(), 4u);
  EXPECT_DOUBLE_EQ(narrow[1], 2.0);
  EXPECT_EQ(tickLabel(0.01), "0.01");
  EXPECT_EQ(tickLabel(0.2), "0.2");
  EXPECT_EQ(tickLabel(1), "1");
  EXPECT_EQ(tickLabel(1000), "1000");
  EXPECT_EQ(tickLabel(1e-3), "1E-3");
  EXPECT_EQ(tickLabel(2e5), "2E5");
}

TEST(FalseColour, LegendBarIsMonotoneAndTicksArePlaced) {
  const int w = 40, h = 30;
  std::vector<float> lum(w * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) lum[size_t(y) * w + x] = float(std::pow(10.0, -1.0 + 4.0 * x / (w - 1)));
  FalseColourParams p;
  p.auto_range = false;
  p.range = {0.1, 1000};
  const FalseColourImage fc = falseColour(lum, w, h, p);
  EXPECT_GE(fc.map_height, 256);
  EXPECT_EQ(fc.map_width, w * fc.scale);
  EXPECT_GT(fc.width, fc.map_width);
  // Bar: brighter towards the top (hi), strictly ordered over the bar's height.
  const int bx = (fc.bar_x0 + fc.bar_x1) / 2;
  double prev = 1e9;
  for (int y = fc.bar_y0; y < fc.bar_y1; ++y) {
    const double l = relLuminance(fc.pixel(bx, y));
    EXPECT_LE(l, prev + 1e-3) << y;
    prev = std::min(prev, l);
  }
  EXPECT_GT(relLuminance(fc.pixel(bx, fc.bar_y0)), 5 * relLuminance(fc.pixel(bx, fc.bar_y1 - 1)));
  // Ticks: decades 0.1 .. 1000, rows decreasing with value, evenly spaced (log scale).
  ASSERT_EQ(fc.ticks.size(), 5u);
  for (size_t i = 1; i < fc.ticks.size(); ++i) {
    EXPECT_LT(fc.ticks[i].second, fc.ticks[i - 1].second);
    const int gap = fc.ticks[i - 1].second - fc.ticks[i].second;
    EXPECT_NEAR(gap, (fc.bar_y1 - fc.bar_y0) / 4.0, 1.5);
  }
  // The map colour of a pixel equals the bar colour at its luminance's tick.
  const int x_1cd = int(std::lround((w - 1) * 0.25));  // 10^(−1 + 4·0.25) = 1 cd/m²
  const auto c_map = fc.pixel(x_1cd * fc.scale, 0);
  const auto c_bar = fc.pixel(bx, fc.ticks[1].second);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(c_map[k], c_bar[k], 6);
  // Labels are ink (black) pixels right of the ticks.
  int ink = 0;
  for (int y = 0; y < fc.height; ++y)
    for (int x = fc.bar_x1 + 2; x < fc.width; ++x) ink += fc.pixel(x, y) == std::array<uint8_t, 3>{0, 0, 0};
  EXPECT_GT(ink, 5 * 12);  // five labels of at least ~12 pixels each
}

TEST(FalseColour, MaskOutlinesAndNonFinite) {
  const int w = 16, h = 16;
  std::vector<float> lum(w * h, 1.0f);
  lum[0] = NAN;
  SignMasks m;
  m.width = w;
  m.height = h;
  m.label.assign(w * h, 0);
  for (int y = 4; y < 8; ++y)
    for (int x = 4; x < 8; ++x) m.label[size_t(y) * w + x] = uint8_t(MaskLabel::Sign);
  FalseColourParams p;
  p.min_height = 16;
  const FalseColourImage fc = falseColour(lum, w, h, p, &m);
  EXPECT_EQ(fc.scale, 1);
  EXPECT_EQ(fc.pixel(0, 0), (std::array<uint8_t, 3>{255, 0, 255}));
  EXPECT_EQ(fc.pixel(4, 4), (std::array<uint8_t, 3>{255, 255, 255}));  // outline
  EXPECT_NE(fc.pixel(5, 5), (std::array<uint8_t, 3>{255, 255, 255}));  // interior keeps its colour
}

TEST(FalseColour, TextDrawing) {
  std::vector<uint8_t> rgb(3 * 40 * 10, 255);
  const int wdt = drawText(rgb, 40, 10, 1, 1, "10", {0, 0, 0});
  EXPECT_EQ(wdt, 12);
  EXPECT_EQ(textWidth("10"), 11);
  int ink = 0;
  for (size_t i = 0; i < rgb.size(); i += 3) ink += rgb[i] == 0;
  EXPECT_EQ(ink, 10 + 19);  // pixels of the glyphs '1' and '0'
}

}  // namespace
}  // namespace smokevis
