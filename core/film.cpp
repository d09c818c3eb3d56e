#include "core/film.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStandardAttributes.h>
#include <ImfStringAttribute.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "core/error.h"

namespace smokevis {

std::string spectralChannelName(int band) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "S0.%.6f", double(bandCenter(band)));
  std::string s = buf;
  std::replace(s.begin(), s.end(), '.', ',');
  s[2] = '.';  // "S0," -> "S0."
  return s + "nm";
}

std::vector<float> luminanceOf(const Image& image) {
  std::vector<float> y(image.pixels.size());
  for (size_t i = 0; i < y.size(); ++i) y[i] = float(photometric(image.pixels[i]));
  return y;
}

void writeSpectralExr(const Image& image, const std::string& path) {
  const int W = image.width, H = image.height;
  if (W <= 0 || H <= 0 || image.pixels.size() != size_t(W) * size_t(H))
    throw std::runtime_error("writeSpectralExr: empty or inconsistent image for " + path);
  const size_t n = size_t(W) * size_t(H);
  // Planar buffers: 41 bands, then Y, R, G, B.
  std::vector<float> planes(n * (kSpectrumBands + 4));
  for (size_t i = 0; i < n; ++i) {
    const Spectrum& s = image.pixels[i];
    for (int b = 0; b < kSpectrumBands; ++b) planes[size_t(b) * n + i] = s[b];
    const XYZ c = toXYZ(s);
    const RGB rgb = xyzToLinearSRGB(c);
    planes[size_t(kSpectrumBands) * n + i] = float(c.y);
    planes[size_t(kSpectrumBands + 1) * n + i] = float(rgb.r);
    planes[size_t(kSpectrumBands + 2) * n + i] = float(rgb.g);
    planes[size_t(kSpectrumBands + 3) * n + i] = float(rgb.b);
  }
  Imf::Header header(W, H);
  header.compression() = Imf::ZIP_COMPRESSION;
  header.insert("spectralLayoutVersion", Imf::StringAttribute("1.0"));
  header.insert("emissiveUnits", Imf::StringAttribute("W.m^-2.sr^-1"));
  header.insert("luminanceUnits", Imf::StringAttribute("Y: cd.m^-2; R,G,B: linear sRGB scaled to cd.m^-2"));
  Imf::addChromaticities(header, Imf::Chromaticities());  // Rec. 709 / sRGB primaries, D65
  Imf::FrameBuffer fb;
  auto add = [&](const std::string& name, size_t plane) {
    header.channels().insert(name, Imf::Channel(Imf::FLOAT));
    fb.insert(name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(planes.data() + plane * n), sizeof(float),
                               sizeof(float) * size_t(W)));
  };
  for (int b = 0; b < kSpectrumBands; ++b) add(spectralChannelName(b), size_t(b));
  add("Y", kSpectrumBands);
  add("R", kSpectrumBands + 1);
  add("G", kSpectrumBands + 2);
  add("B", kSpectrumBands + 3);
  try {
    Imf::OutputFile file(path.c_str(), header);
    file.setFrameBuffer(fb);
    file.writePixels(H);
  } catch (const std::exception& e) {
    throw InputError(path, "", std::string("cannot write EXR: ") + e.what());
  }
}

Image readSpectralExr(const std::string& path) {
  if (!std::filesystem::exists(path)) throw InputError(path, "", "file not found (expected a spectral OpenEXR image)");
  try {
    Imf::InputFile file(path.c_str());
    const Imath::Box2i dw = file.header().dataWindow();
    const int W = dw.max.x - dw.min.x + 1, H = dw.max.y - dw.min.y + 1;
    const size_t n = size_t(W) * size_t(H);
    std::vector<float> planes(n * kSpectrumBands);
    Imf::FrameBuffer fb;
    const Imf::ChannelList& ch = file.header().channels();
    for (int b = 0; b < kSpectrumBands; ++b) {
      const std::string name = spectralChannelName(b);
      if (!ch.findChannel(name))
        throw InputError(path, name, "missing spectral channel (expected the 41 channels S0.380,000000nm ... "
                                     "S0.780,000000nm of the JCGT 2021 spectral layout)");
      char* base = reinterpret_cast<char*>(planes.data() + size_t(b) * n) -
                   (ptrdiff_t(dw.min.x) + ptrdiff_t(dw.min.y) * W) * ptrdiff_t(sizeof(float));
      fb.insert(name, Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * size_t(W)));
    }
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    Image img(W, H);
    for (size_t i = 0; i < n; ++i)
      for (int b = 0; b < kSpectrumBands; ++b) img.pixels[i][b] = planes[size_t(b) * n + i];
    return img;
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(path, "", std::string("cannot read as OpenEXR: ") + e.what());
  }
}

float autoExposureScale(const Image& image) {
  std::vector<float> y = luminanceOf(image);
  y.erase(std::remove_if(y.begin(), y.end(), [](float v) { return !std::isfinite(v); }), y.end());
  if (y.empty()) return 1.0f;
  const size_t k = std::min(y.size() - 1, size_t(0.99 * double(y.size())));
  std::nth_element(y.begin(), y.begin() + ptrdiff_t(k), y.end());
  const float p99 = y[k];
  return p99 > 0 ? 1.0f / p99 : 1.0f;
}

namespace {
inline unsigned char encodeSRGB(double v) {
  if (!(v > 0)) v = 0;  // also catches NaN
  v = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
  return (unsigned char)std::lround(std::clamp(v, 0.0, 1.0) * 255.0);
}
}  // namespace

void writePng(const Image& image, const std::string& path, float exposure_stops) {
  const float scale = std::isfinite(exposure_stops) ? std::exp2(exposure_stops) : autoExposureScale(image);
  std::vector<unsigned char> rgb(image.pixels.size() * 3);
  for (size_t i = 0; i < image.pixels.size(); ++i) {
    const RGB c = xyzToLinearSRGB(toXYZ(image.pixels[i]));
    rgb[3 * i + 0] = encodeSRGB(c.r * scale);
    rgb[3 * i + 1] = encodeSRGB(c.g * scale);
    rgb[3 * i + 2] = encodeSRGB(c.b * scale);
  }
  writePngRgb8(rgb, image.width, image.height, path);
}

void writePngRgb8(const std::vector<unsigned char>& rgb, int width, int height, const std::string& path) {
  if (width <= 0 || height <= 0 || rgb.size() != size_t(width) * size_t(height) * 3)
    throw std::runtime_error("writePngRgb8: inconsistent buffer for " + path);
  png_image im;
  std::memset(&im, 0, sizeof im);
  im.version = PNG_IMAGE_VERSION;
  im.width = png_uint_32(width);
  im.height = png_uint_32(height);
  im.format = PNG_FORMAT_RGB;
  if (!png_image_write_to_file(&im, path.c_str(), 0, rgb.data(), 0, nullptr)) {
    const std::string msg = im.message;
    png_image_free(&im);
    throw InputError(path, "", "cannot write PNG: " + msg);
  }
}

}  // namespace smokevis
