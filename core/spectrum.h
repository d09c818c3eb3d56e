#pragma once
// Spectra and photometry. A Spectrum is a fixed 41-band vector, 380-780 nm at 10 nm: band b
// covers [380 + 10b - 5, 380 + 10b + 5] nm and holds the band-averaged spectral quantity (per nm).
// Photometry: X_v = K_m * integral(V(lambda) X_e,lambda d lambda), K_m = 683 lm/W, V = CIE 1931 ybar,
// evaluated as K_m * sum_b X_b * ybar_b * 10 nm with band-averaged CMFs (CIE 15:2004).
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace smokevis {

constexpr int kSpectrumBands = 41;
constexpr float kLambdaMin = 380.0f;  // centre of the first band, nm
constexpr float kLambdaStep = 10.0f;  // band width, nm
constexpr float kLambdaMax = kLambdaMin + kLambdaStep * (kSpectrumBands - 1);
constexpr double kLuminousEfficacy = 683.0;  // K_m, lm/W

inline constexpr float bandCenter(int b) { return kLambdaMin + kLambdaStep * float(b); }

struct Spectrum {
  std::array<float, kSpectrumBands> v{};

  constexpr Spectrum() = default;
  explicit constexpr Spectrum(float c) { v.fill(c); }
  float& operator[](int i) { return v[i]; }
  float operator[](int i) const { return v[i]; }

  // The binary operators are always inlined: GCC kept them out of line in the volume code's hot
  // loops (~12 % of the spatio-temporal benchmark's samples in the call), ~3 % of an ARIC smoke
  // render, the same numbers.
#define SMOKEVIS_SPECTRUM_OP(op)                                                      \
  Spectrum& operator op##=(const Spectrum& o) {                                       \
    for (int i = 0; i < kSpectrumBands; ++i) v[i] op## = o.v[i];                      \
    return *this;                                                                     \
  }                                                                                   \
  Spectrum& operator op##=(float s) {                                                 \
    for (int i = 0; i < kSpectrumBands; ++i) v[i] op## = s;                           \
    return *this;                                                                     \
  }                                                                                   \
  [[gnu::always_inline]] Spectrum operator op(const Spectrum& o) const { Spectrum r = *this; return r op## = o; } \
  [[gnu::always_inline]] Spectrum operator op(float s) const { Spectrum r = *this; return r op## = s; }
  SMOKEVIS_SPECTRUM_OP(+)
  SMOKEVIS_SPECTRUM_OP(-)
  SMOKEVIS_SPECTRUM_OP(*)
  SMOKEVIS_SPECTRUM_OP(/)
#undef SMOKEVIS_SPECTRUM_OP

  float sum() const { float s = 0; for (float x : v) s += x; return s; }
  float average() const { return sum() / float(kSpectrumBands); }
  // The first band's value that no later band exceeds: m = v[0]; m = x > m ? x : m over the bands
  // (so a NaN counts only in band 0). Computed in 8 independent lanes (SIMD; one serial chain of 41
  // comparisons was a visible part of a path vertex), which gives the same value except possibly
  // the sign of a zero maximum; that case takes the serial loop, so the result is bit for bit it.
  float maxValue() const {
    float m[8];
    for (float& x : m) x = v[0];
    constexpr int kFull = kSpectrumBands / 8 * 8;
    for (int i = 0; i < kFull; i += 8)
      for (int k = 0; k < 8; ++k) m[k] = v[i + k] > m[k] ? v[i + k] : m[k];
    float r = m[0];
    for (int k = 1; k < 8; ++k) r = m[k] > r ? m[k] : r;
    for (int i = kFull; i < kSpectrumBands; ++i) r = v[i] > r ? v[i] : r;
    return r == 0.0f ? serialMaxValue() : r;
  }
  float serialMaxValue() const { float m = v[0]; for (float x : v) m = x > m ? x : m; return m; }
  float minValue() const { float m = v[0]; for (float x : v) m = x < m ? x : m; return m; }
  // Both on the bit patterns, without early exit, so they vectorise: black = every band is +-0,
  // finite = no band has the all-ones exponent of Inf/NaN.
  bool isBlack() const {
    uint32_t any = 0;
    for (float x : v) any |= std::bit_cast<uint32_t>(x) & 0x7fffffffu;
    return any == 0;
  }
  bool isFinite() const {
    uint32_t bad = 0;
    for (float x : v) bad |= uint32_t((std::bit_cast<uint32_t>(x) & 0x7f800000u) == 0x7f800000u);
    return bad == 0;
  }
  bool operator==(const Spectrum& o) const { return v == o.v; }
};

inline Spectrum operator*(float s, const Spectrum& a) { return a * s; }
Spectrum exp(const Spectrum& a);
Spectrum sqrt(const Spectrum& a);
Spectrum clampZero(const Spectrum& a);
Spectrum max(const Spectrum& a, const Spectrum& b);

// --- construction ---------------------------------------------------------------------------
// Band average of the piecewise-linear function through (nm[i], value[i]); outside the table the
// end values are held (`hold_ends`) or taken as zero.
Spectrum spectrumFromTable(const std::vector<double>& nm, const std::vector<double>& values,
                           bool hold_ends = true);
// Reads column `column` of a CSV table whose first column is wavelength in nm ('#' lines are
// comments, the first non-comment line is the header). Throws InputError naming the file.
Spectrum spectrumFromCsv(const std::string& path, const std::string& column);
// Planck's law, spectral radiance in W m^-2 sr^-1 nm^-1, band-averaged.
Spectrum blackbody(double temperature_kelvin);
// CIE illuminant D65 relative SPD (100 at 560 nm), band-averaged.
Spectrum illuminantD65();
// CIE illuminant A (Planckian at 2856 K), relative SPD normalised to 100 at 560 nm.
Spectrum illuminantA();
// A line of `power` (W, or any radiometric unit) at wavelength `nm`, deposited into the band
// that contains it (as power per nm of the band), scaled so that its luminous flux is exact:
// photometric(monochromatic(l, P)) = K_m P V(l) (docs/method.md, "Lines").
Spectrum monochromatic(double nm, double power);
// Bounded RGB -> reflectance upsampling (see docs/method.md): r,g,b in [0,1] give a smooth
// spectrum in [min(r,g,b), max(r,g,b)], with (1,1,1) -> 1 and (0,0,0) -> 0 exactly.
Spectrum reflectanceFromRGB(float r, float g, float b);

// --- band-averaged colour-matching functions --------------------------------------------------
const Spectrum& cieX();
const Spectrum& cieY();  // = photopic V(lambda)
const Spectrum& cieZ();

struct XYZ {
  double x = 0, y = 0, z = 0;
};
struct RGB {
  double r = 0, g = 0, b = 0;
};

// Absolute tristimulus values: K_m * sum(S * cmf * 10 nm). For spectral radiance
// (W m^-2 sr^-1 nm^-1) Y is luminance in cd/m^2; for spectral irradiance Y is illuminance in lux;
// for spectral power (W/nm) Y is luminous flux in lm.
XYZ toXYZ(const Spectrum& s);
// The photometric value (Y) alone.
double photometric(const Spectrum& s);
// Linear sRGB (D65 white) from XYZ, IEC 61966-2-1 matrix.
RGB xyzToLinearSRGB(const XYZ& c);
// Radiometric integral sum(S * 10 nm) (e.g. W/m^2 from W/m^2/nm).
double radiometric(const Spectrum& s);

}  // namespace smokevis
