#include "core/spectrum.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <fstream>
#include <sstream>

#include "core/cie_tables.h"
#include "core/error.h"

namespace smokevis {

// e^x band by band without libm's scalar expf (which was ~15 % of a smoke render with the
// caches: every transmittance is one): Cody-Waite range reduction x = k ln2 + r, |r| <= ln2 / 2,
// e^r by the degree-7 minimax-type polynomial of Cephes' expf (S. L. Moshier, "Methods and
// Programs for Mathematical Functions", 1989), 2^k put into the exponent bits. Branch-free, so
// the loop vectorises (AVX2: 8 bands per step). Within 2 ulp of std::exp over the normal range;
// below -86.6 (e^x < 2.3e-38, next to the smallest normal float) 0, above 88.72 +inf, NaN stays
// NaN (tests/core/spectrum_test.cpp). 2^k as 2^(k-1) * 2, so that k = 128 (x up to 88.72) stays
// finite.
Spectrum exp(const Spectrum& a) {
  constexpr float kLo = -86.6f, kHi = 88.72283f;
  constexpr float kLog2e = 1.44269504088896341f, kC1 = 0.693359375f, kC2 = -2.12194440e-4f;
  Spectrum out;
  for (int i = 0; i < kSpectrumBands; ++i) {
    const float x = a[i];
    float xc = x < kLo ? kLo : x;  // selects, not std::min / max: they vectorise (CMakeLists.txt)
    xc = xc > kHi ? kHi : xc;
    const float k = std::floor(xc * kLog2e + 0.5f);
    const float r = (xc - k * kC1) - k * kC2;
    float p = 1.9875691500e-4f;
    p = p * r + 1.3981999507e-3f;
    p = p * r + 8.3334519073e-3f;
    p = p * r + 4.1665795894e-2f;
    p = p * r + 1.6666665459e-1f;
    p = p * r + 5.0000001201e-1f;
    const float er = p * r * r + r + 1.0f;
    const float scale = std::bit_cast<float>(uint32_t(int32_t(k) + 126) << 23);  // 2^(k-1)
    float y = er * scale * 2.0f;
    y = x < kLo ? 0.0f : y;
    y = x > kHi ? std::numeric_limits<float>::infinity() : y;
    out[i] = x != x ? x : y;
  }
  return out;
}
Spectrum sqrt(const Spectrum& a) {
  Spectrum r;
  for (int i = 0; i < kSpectrumBands; ++i) r[i] = std::sqrt(std::max(0.0f, a[i]));
  return r;
}
Spectrum clampZero(const Spectrum& a) {
  Spectrum r;
  for (int i = 0; i < kSpectrumBands; ++i) r[i] = a[i] > 0 ? a[i] : 0.0f;
  return r;
}
Spectrum max(const Spectrum& a, const Spectrum& b) {
  Spectrum r;
  for (int i = 0; i < kSpectrumBands; ++i) r[i] = std::max(a[i], b[i]);
  return r;
}

namespace {
// Exact integral over [a,b] of the piecewise-linear interpolant of the table; outside the table
// the end values are held (`hold`) or the function is zero.
// The table's piecewise-linear interpolant at x, end values held outside.
double tableValue(const double* nm, const double* val, int n, double x) {
  if (x <= nm[0]) return val[0];
  if (x >= nm[n - 1]) return val[n - 1];
  const int i = int(std::upper_bound(nm, nm + n, x) - nm) - 1;
  const double t = (x - nm[i]) / (nm[i + 1] - nm[i]);
  return val[i] * (1 - t) + val[i + 1] * t;
}

double integrateTable(const double* nm, const double* val, int n, double a, double b, bool hold) {
  auto f = [&](double x) { return tableValue(nm, val, n, x); };
  if (!hold) {
    a = std::max(a, nm[0]);
    b = std::min(b, nm[n - 1]);
    if (b <= a) return 0.0;
  }
  double sum = 0, x0 = a, f0 = f(a);  // trapezoids between break points are exact
  for (int i = 0; i < n; ++i) {
    if (nm[i] <= a || nm[i] >= b) continue;
    sum += 0.5 * (f0 + val[i]) * (nm[i] - x0);
    x0 = nm[i];
    f0 = val[i];
  }
  return sum + 0.5 * (f0 + f(b)) * (b - x0);
}

Spectrum bandAverage(const double* nm, const double* val, int n, bool hold) {
  Spectrum s;
  for (int b = 0; b < kSpectrumBands; ++b) {
    const double lo = bandCenter(b) - 0.5 * kLambdaStep, hi = bandCenter(b) + 0.5 * kLambdaStep;
    s[b] = float(integrateTable(nm, val, n, lo, hi, hold) / kLambdaStep);
  }
  return s;
}

Spectrum makeCmf(const double* v) { return bandAverage(cie::kCmfNm, v, cie::kCmfCount, false); }
}  // namespace

Spectrum spectrumFromTable(const std::vector<double>& nm, const std::vector<double>& values, bool hold_ends) {
  if (nm.size() != values.size() || nm.empty())
    throw InputError("", "spectrum", "table needs as many values as wavelengths, and at least one");
  for (size_t i = 1; i < nm.size(); ++i)
    if (!(nm[i] > nm[i - 1])) throw InputError("", "spectrum", "wavelengths must increase strictly");
  if (nm.size() == 1) return Spectrum(float(values[0]));
  return bandAverage(nm.data(), values.data(), int(nm.size()), hold_ends);
}

Spectrum spectrumFromCsv(const std::string& path, const std::string& column) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot open spectrum file");
  std::string line;
  std::vector<std::string> header;
  int col = -1;
  std::vector<double> nm, val;
  int lineno = 0;
  auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string f;
    while (std::getline(ss, f, ',')) {
      while (!f.empty() && (f.back() == '\r' || f.back() == ' ')) f.pop_back();
      while (!f.empty() && f.front() == ' ') f.erase(f.begin());
      out.push_back(f);
    }
    return out;
  };
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#' || line == "\r") continue;
    auto fields = split(line);
    if (header.empty()) {
      header = fields;
      for (size_t i = 1; i < header.size(); ++i)
        if (header[i] == column) col = int(i);
      if (col < 0) {
        std::string have;
        for (size_t i = 1; i < header.size(); ++i) have += (i > 1 ? ", " : "") + header[i];
        throw InputError(path, "column '" + column + "'", "no such column; the file has: " + have);
      }
      continue;
    }
    if (int(fields.size()) <= col)
      throw InputError(path, "line " + std::to_string(lineno), "expected at least " + std::to_string(col + 1) + " columns");
    try {
      size_t p1 = 0, p2 = 0;
      const double x = std::stod(fields[0], &p1), y = std::stod(fields[col], &p2);
      if (p1 != fields[0].size() || p2 != fields[col].size()) throw std::invalid_argument("trailing");
      if (!std::isfinite(x) || !std::isfinite(y)) throw std::invalid_argument("nonfinite");
      nm.push_back(x);
      val.push_back(y);
    } catch (const std::exception&) {
      throw InputError(path, "line " + std::to_string(lineno), "expected finite numbers (nm," + column + ")");
    }
  }
  if (nm.empty()) throw InputError(path, "", "no data rows");
  try {
    return spectrumFromTable(nm, val, true);
  } catch (const InputError& e) {
    throw InputError(path, column, e.what());
  }
}

Spectrum blackbody(double T) {
  // B_lambda(T) = 2hc^2 / lambda^5 / (exp(hc / (lambda k T)) - 1), W m^-2 sr^-1 m^-1 -> per nm.
  constexpr double h = 6.62607015e-34, c = 299792458.0, k = 1.380649e-23;
  Spectrum s;
  constexpr int sub = 20;
  for (int b = 0; b < kSpectrumBands; ++b) {
    double acc = 0;
    for (int j = 0; j < sub; ++j) {
      const double l = (bandCenter(b) - 0.5 * kLambdaStep + (j + 0.5) * kLambdaStep / sub) * 1e-9;
      acc += 2 * h * c * c / std::pow(l, 5) / std::expm1(h * c / (l * k * T)) * 1e-9;
    }
    s[b] = float(acc / sub);
  }
  return s;
}

Spectrum illuminantD65() {
  static const Spectrum s = bandAverage(cie::kD65Nm, cie::kD65, cie::kD65Count, true);
  return s;
}

Spectrum illuminantA() {
  static const Spectrum s = [] {
    const Spectrum b = blackbody(2856.0);
    return b * (100.0f / b[18]);  // normalise to 100 at 560 nm (band 18)
  }();
  return s;
}

// A line at lambda deposited into band b with its luminous flux kept:
//   s_b = (P / dlambda) * V(lambda) / Vbar_b,  so  K_m sum_b s_b Vbar_b dlambda = K_m P V(lambda)
// (CIE 15:2004: 1 W at 555 nm is 683 lm). Putting P itself into the band would give
// K_m P Vbar_b instead, 0.7 % low at 555 nm, where V is at its peak and its band average below it.
// The band's radiant power is then P V(lambda)/Vbar_b (within 1 % of P near the peak of V); where
// V is zero at the line or over the band the power is deposited unscaled.
Spectrum monochromatic(double nm, double power) {
  Spectrum s;
  int b = int(std::floor((nm - (kLambdaMin - 0.5 * kLambdaStep)) / kLambdaStep));
  if (b < 0 || b >= kSpectrumBands) return s;
  const double v_line = (nm < cie::kCmfNm[0] || nm > cie::kCmfNm[cie::kCmfCount - 1])
                            ? 0.0
                            : tableValue(cie::kCmfNm, cie::kCmfY, cie::kCmfCount, nm);
  const double v_band = cieY()[b];
  const double scale = (v_line > 0.0 && v_band > 0.0) ? v_line / v_band : 1.0;
  s[b] = float(power * scale / kLambdaStep);
  return s;
}

Spectrum reflectanceFromRGB(float r, float g, float b) {
  // Partition of unity over wavelength: B_b + B_g + B_r = 1, each in [0,1], smooth logistic
  // edges at 490 nm (blue/green) and 585 nm (green/red). rho = r B_r + g B_g + b B_b is then
  // bounded by min/max of (r,g,b) and reproduces greys exactly.
  auto clamp01 = [](float x) { return std::min(1.0f, std::max(0.0f, x)); };
  r = clamp01(r); g = clamp01(g); b = clamp01(b);
  Spectrum s;
  for (int i = 0; i < kSpectrumBands; ++i) {
    const float l = bandCenter(i);
    const float sb = 1.0f / (1.0f + std::exp((l - 490.0f) / 12.0f));
    const float sr = 1.0f / (1.0f + std::exp(-(l - 585.0f) / 12.0f));
    const float sg = std::max(0.0f, 1.0f - sb - sr);
    s[i] = (r * sr + g * sg + b * sb) / (sr + sg + sb);
  }
  return s;
}

const Spectrum& cieX() { static const Spectrum s = makeCmf(cie::kCmfX); return s; }
const Spectrum& cieY() { static const Spectrum s = makeCmf(cie::kCmfY); return s; }
const Spectrum& cieZ() { static const Spectrum s = makeCmf(cie::kCmfZ); return s; }

XYZ toXYZ(const Spectrum& s) {
  const Spectrum &X = cieX(), &Y = cieY(), &Z = cieZ();
  double x = 0, y = 0, z = 0;
  for (int i = 0; i < kSpectrumBands; ++i) {
    x += double(s[i]) * X[i];
    y += double(s[i]) * Y[i];
    z += double(s[i]) * Z[i];
  }
  const double k = kLuminousEfficacy * kLambdaStep;
  return {x * k, y * k, z * k};
}

double photometric(const Spectrum& s) {
  const Spectrum& Y = cieY();
  double y = 0;
  for (int i = 0; i < kSpectrumBands; ++i) y += double(s[i]) * Y[i];
  return y * kLuminousEfficacy * kLambdaStep;
}

double radiometric(const Spectrum& s) {
  double a = 0;
  for (int i = 0; i < kSpectrumBands; ++i) a += s[i];
  return a * kLambdaStep;
}

RGB xyzToLinearSRGB(const XYZ& c) {
  return {3.2404542 * c.x - 1.5371385 * c.y - 0.4985314 * c.z,
          -0.9692660 * c.x + 1.8760108 * c.y + 0.0415560 * c.z,
          0.0556434 * c.x - 0.2040259 * c.y + 1.0572252 * c.z};
}

}  // namespace smokevis
