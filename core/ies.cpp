#include "core/ies.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "core/error.h"

// IES LM-63-1995 / LM-63-2002 ("IESNA:LM-63-2002"), also the 1991 and untagged 1986 variants,
// which share the layout after the TILT line:
//   <#lamps> <lumens/lamp> <candela multiplier> <#vertical> <#horizontal> <photometric type>
//   <units type> <width> <length> <height>
//   <ballast factor> <ballast-lamp photometric factor ("future use" in 2002)> <input watts>
//   <vertical angles> <horizontal angles> <candela values, one block of #vertical per horizontal>
// Only photometric type C and TILT=NONE are supported. Candela values are multiplied by the
// candela multiplier, the ballast factor and the ballast-lamp photometric factor (LM-63 §4.14).

namespace smokevis {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

std::string trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace((unsigned char)s[a])) ++a;
  while (b > a && std::isspace((unsigned char)s[b - 1])) --b;
  return s.substr(a, b - a);
}

class Tokens {
 public:
  Tokens(std::string file, std::vector<std::string> t) : file_(std::move(file)), t_(std::move(t)) {}
  double number(const std::string& field) {
    if (i_ >= t_.size()) throw InputError(file_, field, "the file ends before this value");
    const std::string& s = t_[i_++];
    size_t p = 0;
    double v = 0;
    try {
      v = std::stod(s, &p);
    } catch (const std::exception&) {
      p = 0;
    }
    if (p != s.size() || !std::isfinite(v)) throw InputError(file_, field, "expected a finite number, got '" + s + "'");
    return v;
  }
  int integer(const std::string& field, int lo) {
    const double v = number(field);
    if (v != std::floor(v) || v < lo || v > 1e6)
      throw InputError(file_, field, "expected an integer >= " + std::to_string(lo) + ", got " + t_[i_ - 1]);
    return int(v);
  }
  size_t remaining() const { return t_.size() - i_; }

 private:
  std::string file_;
  std::vector<std::string> t_;
  size_t i_ = 0;
};

std::string fmt(double x) {
  std::ostringstream o;
  o << x;
  return o.str();
}

// Integral over [g0, g1] (radians) of the linear hats (g1 - g)/(g1 - g0) and (g - g0)/(g1 - g0)
// times sin g. Uses  int sin = -cos,  int g sin g = sin g - g cos g.
void hatSinIntegrals(double g0, double g1, double* w0, double* w1) {
  const double d = g1 - g0;
  const double i0 = std::cos(g0) - std::cos(g1);                                    // int sin g
  const double i1 = (std::sin(g1) - g1 * std::cos(g1)) - (std::sin(g0) - g0 * std::cos(g0));  // int g sin g
  *w1 = (i1 - g0 * i0) / d;
  *w0 = (g1 * i0 - i1) / d;
}

}  // namespace

std::shared_ptr<IesProfile> loadIes(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot open IES file");
  std::string line;
  bool tilt_found = false;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const std::string t = trim(line);
    if (t.rfind("TILT", 0) == 0) {
      const size_t eq = t.find('=');
      const std::string v = eq == std::string::npos ? "" : trim(t.substr(eq + 1));
      if (v != "NONE")
        throw InputError(path, "TILT (line " + std::to_string(lineno) + ")",
                         "only TILT=NONE is supported (got TILT=" + v +
                             "); tilt tables are not implemented: re-export the file without lamp tilt data");
      tilt_found = true;
      break;
    }
  }
  if (!tilt_found) throw InputError(path, "TILT", "no TILT= line found: not an IES LM-63 file");

  std::vector<std::string> toks;
  while (std::getline(in, line)) {
    for (char& c : line)
      if (c == ',') c = ' ';
    std::istringstream ss(line);
    std::string w;
    while (ss >> w) toks.push_back(w);
  }
  Tokens tk(path, std::move(toks));

  auto p = std::make_shared<IesProfile>();
  p->file = path;
  tk.integer("number of lamps", 1);
  const double lumens = tk.number("lumens per lamp");
  if (!(lumens > 0 || lumens == -1))
    throw InputError(path, "lumens per lamp", "expected a positive value, or -1 for absolute photometry");
  p->lumens_per_lamp = lumens;
  const double multiplier = tk.number("candela multiplier");
  if (!(multiplier > 0)) throw InputError(path, "candela multiplier", "expected a positive number, got " + fmt(multiplier));
  const int nv = tk.integer("number of vertical angles", 2);
  const int nh = tk.integer("number of horizontal angles", 1);
  const int type = tk.integer("photometric type", 1);
  if (type != 1)
    throw InputError(path, "photometric type",
                     "only type C photometry (1) is supported, got " + std::to_string(type) + (type == 2 ? " (type B)" : type == 3 ? " (type A)" : ""));
  const int units = tk.integer("units type", 1);
  if (units > 2) throw InputError(path, "units type", "expected 1 (feet) or 2 (metres), got " + std::to_string(units));
  tk.number("luminous opening width");
  tk.number("luminous opening length");
  tk.number("luminous opening height");
  const double ballast = tk.number("ballast factor");
  if (!(ballast > 0)) throw InputError(path, "ballast factor", "expected a positive number, got " + fmt(ballast));
  const double blp = tk.number("ballast-lamp photometric factor");
  if (!(blp > 0)) throw InputError(path, "ballast-lamp photometric factor", "expected a positive number, got " + fmt(blp));
  tk.number("input watts");

  p->vertical_deg.resize(nv);
  for (int i = 0; i < nv; ++i) p->vertical_deg[i] = tk.number("vertical angle " + std::to_string(i + 1));
  p->horizontal_deg.resize(nh);
  for (int i = 0; i < nh; ++i) p->horizontal_deg[i] = tk.number("horizontal angle " + std::to_string(i + 1));

  const auto& v = p->vertical_deg;
  for (int i = 1; i < nv; ++i)
    if (!(v[i] > v[i - 1]))
      throw InputError(path, "vertical angle " + std::to_string(i + 1), "vertical angles must increase strictly");
  if (!((v.front() == 0 || v.front() == 90) && (v.back() == 90 || v.back() == 180)))
    throw InputError(path, "vertical angles",
                     "type C vertical angles must run 0..90, 0..180 or 90..180 degrees, got " + fmt(v.front()) + ".." + fmt(v.back()));
  const auto& h = p->horizontal_deg;
  for (int i = 1; i < nh; ++i)
    if (!(h[i] > h[i - 1]))
      throw InputError(path, "horizontal angle " + std::to_string(i + 1), "horizontal angles must increase strictly");
  const bool ok_h = (h.front() == 0 && (h.back() == 0 || h.back() == 90 || h.back() == 180 || h.back() == 360)) ||
                    (h.front() == 90 && h.back() == 270 && nh > 1);
  if (!ok_h)
    throw InputError(path, "horizontal angles",
                     "type C horizontal angles must be 0 only, or run 0..90, 0..180, 0..360 or 90..270 degrees, got " +
                         fmt(h.front()) + ".." + fmt(h.back()));

  const size_t need = size_t(nv) * size_t(nh);
  if (tk.remaining() < need)
    throw InputError(path, "candela values",
                     "expected " + std::to_string(need) + " values (" + std::to_string(nh) + " horizontal x " +
                         std::to_string(nv) + " vertical angles), the file has " + std::to_string(tk.remaining()));
  const double scale = multiplier * ballast * blp;
  p->candela.assign(nh, std::vector<double>(nv));
  for (int j = 0; j < nh; ++j)
    for (int i = 0; i < nv; ++i) {
      const std::string field = "candela value at C=" + fmt(h[j]) + ", gamma=" + fmt(v[i]);
      const double c = tk.number(field);
      if (c < 0) throw InputError(path, field, "candela values must be >= 0, got " + fmt(c));
      p->candela[j][i] = c * scale;
    }
  if (tk.remaining() != 0)
    throw InputError(path, "candela values",
                     std::to_string(tk.remaining()) + " unexpected values after the last candela value");

  // Total flux Phi = int_0^{2pi} int_0^pi I(gamma, C) sin(gamma) dgamma dC, integrated exactly for
  // the bilinear interpolant that candelaAt() evaluates (zero outside the vertical range). Each
  // cell contributes sum over its corners I_ij * Wgamma_i * WC_j, with WC = half the C step.
  double total = 0;
  std::vector<double> wg(nv, 0.0);  // per vertical angle: int hat_i(g) sin g dg
  for (int i = 0; i + 1 < nv; ++i) {
    double w0, w1;
    hatSinIntegrals(v[i] * kDegToRad, v[i + 1] * kDegToRad, &w0, &w1);
    wg[i] += w0;
    wg[i + 1] += w1;
  }
  auto planeIntegral = [&](int j) {
    double s = 0;
    for (int i = 0; i < nv; ++i) s += p->candela[j][i] * wg[i];
    return s;
  };
  if (nh == 1) {
    total = 2.0 * 3.14159265358979323846 * planeIntegral(0);
  } else {
    for (int j = 0; j + 1 < nh; ++j) {
      const double half = 0.5 * (h[j + 1] - h[j]) * kDegToRad;
      total += half * (planeIntegral(j) + planeIntegral(j + 1));
    }
    const double span = h.back() - h.front();  // 90, 180 (0..180 or 90..270) or 360
    total *= 360.0 / span;
  }
  p->total_lumens = total;
  return p;
}

double IesProfile::candelaAt(double gamma_deg, double c_deg) const {
  const auto& v = vertical_deg;
  const auto& h = horizontal_deg;
  if (v.empty() || h.empty()) return 0.0;
  if (!(gamma_deg >= v.front() && gamma_deg <= v.back())) return 0.0;  // also rejects NaN

  // Fold C into the tabulated range (LM-63 symmetries).
  double c = std::fmod(c_deg, 360.0);
  if (c < 0) c += 360.0;
  const double last = h.back();
  if (h.size() == 1) {
    c = 0;
  } else if (h.front() == 90) {  // bilateral about the 90-270 plane: C -> 180 - C
    if (c < 90) c = 180 - c;
    else if (c > 270) c = 540 - c;
  } else if (last == 90) {  // quadrant symmetry
    if (c > 180) c = 360 - c;
    if (c > 90) c = 180 - c;
  } else if (last == 180) {  // bilateral about the 0-180 plane
    if (c > 180) c = 360 - c;
  }
  c = std::clamp(c, h.front(), last);

  auto locate = [](const std::vector<double>& a, double x, size_t* i0, double* t) {
    if (a.size() == 1) {
      *i0 = 0;
      *t = 0;
      return;
    }
    size_t i = size_t(std::upper_bound(a.begin(), a.end(), x) - a.begin());
    i = std::clamp<size_t>(i, 1, a.size() - 1) - 1;
    *i0 = i;
    *t = std::clamp((x - a[i]) / (a[i + 1] - a[i]), 0.0, 1.0);
  };
  size_t iv, ih;
  double tv, th;
  locate(v, gamma_deg, &iv, &tv);
  locate(h, c, &ih, &th);
  const size_t iv1 = std::min(iv + 1, v.size() - 1), ih1 = std::min(ih + 1, h.size() - 1);
  const double a = candela[ih][iv] * (1 - tv) + candela[ih][iv1] * tv;
  const double b = candela[ih1][iv] * (1 - tv) + candela[ih1][iv1] * tv;
  return a * (1 - th) + b * th;
}

double IesProfile::candelaAt(const Vec3& d) const {
  // gamma from the nadir (-z), C counter-clockwise from +x seen from above (+z).
  const double len = std::sqrt(double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z);
  if (!(len > 0)) return 0.0;
  const double cz = std::clamp(-double(d.z) / len, -1.0, 1.0);
  const double gamma = std::acos(cz) / kDegToRad;
  double c = std::atan2(double(d.y), double(d.x)) / kDegToRad;
  if (c < 0) c += 360.0;
  return candelaAt(gamma, c);
}

double IesProfile::maxCandela() const {
  double m = 0;
  for (const auto& row : candela)
    for (double x : row) m = std::max(m, x);
  return m;
}

}  // namespace smokevis
