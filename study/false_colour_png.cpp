// PNG output of false-colour maps (core/film.h writePngRgb8). Kept apart from false_colour.cpp so
// that programs that only build maps in memory (the report) do not need the image writers.
#include "core/film.h"
#include "study/false_colour.h"

namespace smokevis {

void writeFalseColourPng(const FalseColourImage& image, const std::string& path) {
  writePngRgb8(image.rgb, image.width, image.height, path);
}

LogRange writeFalseColourPng(const Image& image, const std::string& path, const FalseColourParams& params,
                             const SignMasks* masks) {
  const FalseColourImage fc = falseColour(luminanceMap(image), image.width, image.height, params, masks);
  writeFalseColourPng(fc, path);
  return fc.range;
}

}  // namespace smokevis
