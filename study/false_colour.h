#pragma once
// False-colour luminance maps: log10 luminance (cd/m²) through a perceptually ordered colormap, with
// a legend bar and tick labels in cd/m² drawn into the image (a built-in 5×7 bitmap font), written
// as PNG through core/film.h writePngRgb8.
//
// Colormap: viridis (van der Walt & Smith, matplotlib 2.0, CC0), sampled at 17 points and
// interpolated linearly in sRGB. Its CIE L* increases monotonically from the darkest to the
// brightest end, so brighter in the scene always reads brighter on the map, and it stays ordered
// for colour-blind readers and in greyscale print.
//
// A study should use one fixed range for all its frames so that colours compare across times;
// autoLogRange gives a range from one image (whole decades around its 0.5–99.5 % percentiles).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "study/visibility_rendered.h"

namespace smokevis {

// sRGB (8-bit) colour at t in [0,1] (clamped).
std::array<uint8_t, 3> falseColourMap(double t);

struct LogRange {
  double lo = 0.01, hi = 1000.0;  // cd/m², lo < hi, both > 0
};
// Whole decades around the 0.5 % and 99.5 % percentiles of the positive finite luminances; at least
// one decade wide. An image without positive values gives [0.01, 1].
LogRange autoLogRange(const std::vector<float>& luminance);
// Position of luminance `l` on the log scale, in [0,1] (l <= lo or non-finite -> 0, >= hi -> 1).
double logScalePosition(double l, const LogRange& range);
// Tick values of the legend: the decades inside the range (and 2·, 5· multiples if that gives fewer
// than three ticks).
std::vector<double> legendTicks(const LogRange& range);
// Tick label: "0.01", "0.5", "1", "20", "1000", or "1E-3" / "2E5" outside 0.01 .. 99999.
std::string tickLabel(double value);

struct FalseColourParams {
  LogRange range;                 // used when !auto_range
  bool auto_range = true;         // autoLogRange(luminance)
  int min_height = 256;           // the map is enlarged by an integer factor to at least this height
  bool draw_masks = true;         // outline the sign (white) and surround (black) masks, if given
};

struct FalseColourImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // 3 bytes per pixel, row-major
  LogRange range;
  int scale = 1;             // enlargement factor of the map
  int map_width = 0, map_height = 0;  // the map occupies [0, map_width) × [0, map_height)
  int bar_x0 = 0, bar_x1 = 0, bar_y0 = 0, bar_y1 = 0;  // legend bar, bar_y0 top = hi, bar_y1 bottom = lo
  std::vector<std::pair<double, int>> ticks;            // (value in cd/m², row)
  std::array<uint8_t, 3> pixel(int x, int y) const {
    const size_t i = 3 * (size_t(y) * width + x);
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

// `luminance` is width × height cd/m² (row-major). Non-finite pixels are drawn magenta.
FalseColourImage falseColour(const std::vector<float>& luminance, int width, int height,
                             const FalseColourParams& params = {}, const SignMasks* masks = nullptr);
void writeFalseColourPng(const FalseColourImage& image, const std::string& path);
// Convenience: luminanceOf(image) -> false colour -> PNG; returns the range used.
LogRange writeFalseColourPng(const Image& image, const std::string& path, const FalseColourParams& params = {},
                             const SignMasks* masks = nullptr);

// Draws `text` (digits . - + E c d m / and '^' for a superscript 2, space) with its top-left corner
// at (x, y), glyphs 5×7 scaled by `scale`, 1 column (scaled) between glyphs. Returns the width drawn.
int drawText(std::vector<uint8_t>& rgb, int width, int height, int x, int y, const std::string& text,
             std::array<uint8_t, 3> colour, int scale = 1);
int textWidth(const std::string& text, int scale = 1);

}  // namespace smokevis
