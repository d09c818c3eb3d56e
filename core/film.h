#pragma once
// Spectral images and their files. EXR follows Fichet, Pacanowski & Wilkie, "An OpenEXR Layout for
// Spectral Images" (JCGT 10(3), 2021): one channel per band "S0.<nm>,000000nm" of spectral radiance
// in W m^-2 sr^-1 nm^-1, header spectralLayoutVersion = "1.0", emissiveUnits = "W.m^-2.sr^-1";
// plus "Y" (luminance, cd/m^2) and linear-sRGB "R","G","B" (luminance-scaled, cd/m^2 units).
#include <string>
#include <vector>

#include "core/spectrum.h"

namespace smokevis {

struct Image {
  int width = 0, height = 0;
  std::vector<Spectrum> pixels;  // row-major, (0,0) top-left

  Image() = default;
  Image(int w, int h) : width(w), height(h), pixels(size_t(w) * size_t(h)) {}
  Spectrum& at(int x, int y) { return pixels[size_t(y) * width + x]; }
  const Spectrum& at(int x, int y) const { return pixels[size_t(y) * width + x]; }
};

// "S0.380,000000nm" for band 0, etc.
std::string spectralChannelName(int band);
// Writes the 41 spectral channels, Y and R,G,B (FLOAT, ZIP). Throws InputError when the file cannot
// be written.
void writeSpectralExr(const Image& image, const std::string& path);
// Reads an image written by writeSpectralExr (or any file with the 41 S0.* channels).
// Throws InputError naming the file and the missing channel.
Image readSpectralExr(const std::string& path);
// Luminance in cd/m^2 per pixel.
std::vector<float> luminanceOf(const Image& image);
// sRGB preview (linear sRGB in cd/m^2 times 2^exposure_stops, then the sRGB transfer curve,
// clipped); auto-exposure (exposure = NaN) maps the 99th percentile of luminance to 1.
void writePng(const Image& image, const std::string& path, float exposure_stops);
// The scale auto-exposure uses: 1 / (99th percentile of luminance), 1 for a black image.
float autoExposureScale(const Image& image);
// 8-bit RGB buffer to PNG (for overlays and false-colour maps).
void writePngRgb8(const std::vector<unsigned char>& rgb, int width, int height, const std::string& path);

}  // namespace smokevis
