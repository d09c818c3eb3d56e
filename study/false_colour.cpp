#include "study/false_colour.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.h"

namespace smokevis {

namespace {

// viridis at t = 0, 1/16, ..., 1 (matplotlib _cm_listed.py, CC0).
constexpr float kViridis[17][3] = {
    {0.267004f, 0.004874f, 0.329415f}, {0.282623f, 0.062532f, 0.390267f}, {0.280255f, 0.165693f, 0.476498f},
    {0.263663f, 0.237631f, 0.518762f}, {0.229739f, 0.322361f, 0.545706f}, {0.199430f, 0.387607f, 0.554642f},
    {0.172719f, 0.448791f, 0.557885f}, {0.149039f, 0.508051f, 0.557250f}, {0.127568f, 0.566949f, 0.550556f},
    {0.120638f, 0.625828f, 0.533488f}, {0.157851f, 0.683765f, 0.501686f}, {0.246070f, 0.738910f, 0.452024f},
    {0.369214f, 0.788888f, 0.382914f}, {0.515992f, 0.831158f, 0.294279f}, {0.678489f, 0.863742f, 0.189503f},
    {0.845561f, 0.887322f, 0.099702f}, {0.993248f, 0.906157f, 0.143936f}};

// 5×7 glyphs, one byte per row, bit 4 = leftmost column.
struct Glyph {
  char c;
  uint8_t rows[7];
};
constexpr Glyph kFont[] = {
    {'0', {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}}, {'1', {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E}},
    {'2', {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}}, {'3', {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E}},
    {'4', {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}}, {'5', {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E}},
    {'6', {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}}, {'7', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}}, {'9', {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}},
    {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C}}, {'-', {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00}},
    {'+', {0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00}}, {'E', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F}},
    {'c', {0x00, 0x00, 0x0E, 0x10, 0x10, 0x11, 0x0E}}, {'d', {0x01, 0x01, 0x0D, 0x13, 0x11, 0x11, 0x0F}},
    {'m', {0x00, 0x00, 0x1A, 0x15, 0x15, 0x11, 0x11}}, {'/', {0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00}},
    {'^', {0x0C, 0x12, 0x04, 0x08, 0x1E, 0x00, 0x00}}, {' ', {0, 0, 0, 0, 0, 0, 0}},
};

const Glyph* findGlyph(char c) {
  for (const Glyph& g : kFont)
    if (g.c == c) return &g;
  return nullptr;
}

void putPixel(std::vector<uint8_t>& rgb, int width, int height, int x, int y, std::array<uint8_t, 3> c) {
  if (x < 0 || y < 0 || x >= width || y >= height) return;
  const size_t i = 3 * (size_t(y) * width + x);
  rgb[i] = c[0];
  rgb[i + 1] = c[1];
  rgb[i + 2] = c[2];
}

}  // namespace

std::array<uint8_t, 3> falseColourMap(double t) {
  if (!std::isfinite(t)) t = 0;
  t = std::clamp(t, 0.0, 1.0) * 16.0;
  const int i = std::min(15, int(t));
  const double f = t - i;
  std::array<uint8_t, 3> c{};
  for (int k = 0; k < 3; ++k) {
    const double v = kViridis[i][k] * (1 - f) + kViridis[i + 1][k] * f;
    c[k] = uint8_t(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
  }
  return c;
}

LogRange autoLogRange(const std::vector<float>& luminance) {
  std::vector<float> v;
  v.reserve(luminance.size());
  for (float l : luminance)
    if (std::isfinite(l) && l > 0) v.push_back(l);
  if (v.empty()) return {0.01, 1.0};
  auto pct = [&](double p) {
    const size_t k = std::min(v.size() - 1, size_t(p * double(v.size() - 1) + 0.5));
    std::nth_element(v.begin(), v.begin() + k, v.end());
    return double(v[k]);
  };
  const double lo = pct(0.005), hi = pct(0.995);
  LogRange r;
  r.lo = std::pow(10.0, std::floor(std::log10(lo) + 1e-9));
  r.hi = std::pow(10.0, std::ceil(std::log10(hi) - 1e-9));
  if (!(r.hi > r.lo)) r.hi = r.lo * 10.0;
  return r;
}

double logScalePosition(double l, const LogRange& range) {
  if (!std::isfinite(l) || l <= range.lo) return 0.0;
  if (l >= range.hi) return 1.0;
  return (std::log10(l) - std::log10(range.lo)) / (std::log10(range.hi) - std::log10(range.lo));
}

std::vector<double> legendTicks(const LogRange& range) {
  auto collect = [&](std::initializer_list<double> mantissas) {
    std::vector<double> t;
    const int k0 = int(std::floor(std::log10(range.lo))) - 1, k1 = int(std::ceil(std::log10(range.hi))) + 1;
    for (int k = k0; k <= k1; ++k)
      for (double m : mantissas) {
        const double v = m * std::pow(10.0, k);
        if (v >= range.lo * (1 - 1e-9) && v <= range.hi * (1 + 1e-9)) t.push_back(v);
      }
    std::sort(t.begin(), t.end());
    return t;
  };
  std::vector<double> t = collect({1.0});
  if (t.size() < 3) t = collect({1.0, 2.0, 5.0});
  // Too many decades for the bar: keep every n-th.
  if (t.size() > 9) {
    const size_t step = (t.size() + 8) / 9;
    std::vector<double> s;
    for (size_t i = 0; i < t.size(); i += step) s.push_back(t[i]);
    t = s;
  }
  return t;
}

std::string tickLabel(double value) {
  char buf[32];
  if (value >= 0.01 && value < 99999.5) {
    // Three significant digits, without exponent notation (1000, not 1e+03).
    std::snprintf(buf, sizeof buf, "%.3g", value);
    std::snprintf(buf, sizeof buf, "%.10g", std::stod(buf));
    return buf;
  }
  const int e = int(std::floor(std::log10(value) + 1e-9));
  const double m = value / std::pow(10.0, e);
  std::snprintf(buf, sizeof buf, "%.2gE%d", m, e);
  return buf;
}

int textWidth(const std::string& text, int scale) {
  return text.empty() ? 0 : int(text.size()) * 6 * scale - scale;
}

int drawText(std::vector<uint8_t>& rgb, int width, int height, int x, int y, const std::string& text,
             std::array<uint8_t, 3> colour, int scale) {
  int cx = x;
  for (char ch : text) {
    const Glyph* g = findGlyph(ch);
    if (g)
      for (int r = 0; r < 7; ++r)
        for (int c = 0; c < 5; ++c)
          if (g->rows[r] & (0x10 >> c))
            for (int sy = 0; sy < scale; ++sy)
              for (int sx = 0; sx < scale; ++sx)
                putPixel(rgb, width, height, cx + c * scale + sx, y + r * scale + sy, colour);
    cx += 6 * scale;
  }
  return cx - x;
}

FalseColourImage falseColour(const std::vector<float>& luminance, int width, int height,
                             const FalseColourParams& params, const SignMasks* masks) {
  if (width <= 0 || height <= 0 || luminance.size() != size_t(width) * size_t(height))
    throw InputError("", "image", "false colour: luminance map size does not match " + std::to_string(width) +
                                      "x" + std::to_string(height));
  FalseColourImage out;
  out.range = params.auto_range ? autoLogRange(luminance) : params.range;
  if (!(out.range.lo > 0) || !(out.range.hi > out.range.lo))
    throw InputError("", "false_colour.range", "expected 0 < lo < hi (cd/m^2)");
  out.scale = std::max(1, (params.min_height + height - 1) / height);
  out.map_width = width * out.scale;
  out.map_height = height * out.scale;

  const int fs = out.map_height >= 400 ? 2 : 1;  // font scale
  const std::vector<double> ticks = legendTicks(out.range);
  int label_w = textWidth("cd/m^", fs);
  for (double t : ticks) label_w = std::max(label_w, textWidth(tickLabel(t), fs));
  const int margin = 8 * fs, bar_w = 14 * fs, tick_len = 4 * fs;
  out.width = out.map_width + margin + bar_w + tick_len + 2 * fs + label_w + margin;
  out.height = std::max(out.map_height, 96 * fs);
  out.rgb.assign(size_t(out.width) * out.height * 3, 255);  // white legend panel

  // The map.
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const float l = luminance[size_t(y) * width + x];
      std::array<uint8_t, 3> c =
          std::isfinite(l) ? falseColourMap(logScalePosition(l, out.range)) : std::array<uint8_t, 3>{255, 0, 255};
      if (params.draw_masks && masks && masks->width == width && masks->height == height) {
        // Outline: a mask pixel with a 4-neighbour of a different label.
        const uint8_t m = masks->label[size_t(y) * width + x];
        if (m != 0) {
          bool edge = false;
          const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
          for (int k = 0; k < 4; ++k) {
            const int nx = x + dx[k], ny = y + dy[k];
            if (nx < 0 || ny < 0 || nx >= width || ny >= height || masks->label[size_t(ny) * width + nx] != m)
              edge = true;
          }
          if (edge) c = m == uint8_t(MaskLabel::Sign) ? std::array<uint8_t, 3>{255, 255, 255}
                                                      : std::array<uint8_t, 3>{0, 0, 0};
        }
      }
      for (int sy = 0; sy < out.scale; ++sy)
        for (int sx = 0; sx < out.scale; ++sx)
          putPixel(out.rgb, out.width, out.height, x * out.scale + sx, y * out.scale + sy, c);
    }

  // Legend bar: top = hi, bottom = lo; the unit above it.
  const std::array<uint8_t, 3> ink{0, 0, 0};
  out.bar_x0 = out.map_width + margin;
  out.bar_x1 = out.bar_x0 + bar_w;
  out.bar_y0 = 7 * fs + 8 * fs;
  out.bar_y1 = out.height - 6 * fs;
  drawText(out.rgb, out.width, out.height, out.bar_x0, 4 * fs, "cd/m^", ink, fs);
  const int bar_h = out.bar_y1 - out.bar_y0;
  for (int y = out.bar_y0; y < out.bar_y1; ++y) {
    const double t = 1.0 - (double(y - out.bar_y0) + 0.5) / double(bar_h);
    const auto c = falseColourMap(t);
    for (int x = out.bar_x0; x < out.bar_x1; ++x) putPixel(out.rgb, out.width, out.height, x, y, c);
  }
  for (double v : ticks) {
    const double t = logScalePosition(v, out.range);
    int y = out.bar_y0 + int(std::lround((1.0 - t) * bar_h));
    y = std::clamp(y, out.bar_y0, out.bar_y1 - 1);
    out.ticks.push_back({v, y});
    for (int x = out.bar_x1; x < out.bar_x1 + tick_len; ++x)
      for (int w = 0; w < fs; ++w) putPixel(out.rgb, out.width, out.height, x, y + w, ink);
    const int ty = std::clamp(y - 3 * fs, 0, out.height - 7 * fs);
    drawText(out.rgb, out.width, out.height, out.bar_x1 + tick_len + 2 * fs, ty, tickLabel(v), ink, fs);
  }
  return out;
}

}  // namespace smokevis
