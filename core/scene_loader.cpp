#include "core/scene_loader.h"

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <algorithm>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <tiny_obj_loader.h>

#include "core/error.h"
#include "core/json_parse.h"
#include "core/ies.h"
#include "core/input_file.h"
#include "core/media_loader.h"

// Scene JSON, "format": "smokevis-scene/1". The format is specified in docs/scene-format.md; this
// file is its only reader. Every error is an InputError(file, JSON path, what is expected).

namespace smokevis {
namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

constexpr double kPiD = 3.14159265358979323846;
constexpr double kMaxLightAmount = 1e12;   // cd, cd/m2 or lx: far beyond any real source

std::string typeName(const json& j) {
  switch (j.type()) {
    case json::value_t::null: return "null";
    case json::value_t::object: return "an object";
    case json::value_t::array: return "an array";
    case json::value_t::string: return "a string";
    case json::value_t::boolean: return "a boolean";
    case json::value_t::binary: return "binary data";
    case json::value_t::discarded: return "nothing";
    default: return "a number";
  }
}

std::string fmt(double x) {
  std::ostringstream o;
  o << x;
  return o.str();
}

std::string joinKeys(const std::vector<std::string>& keys) {
  std::string s;
  for (size_t i = 0; i < keys.size(); ++i) s += (i ? ", " : "") + keys[i];
  return s.empty() ? "(none)" : s;
}

// Affine map p -> A p + t (row-major 3x3 A), double precision.
struct Affine {
  double a[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  double t[3] = {0, 0, 0};
  Vec3d apply(const Vec3d& p) const {
    return {a[0][0] * p.x + a[0][1] * p.y + a[0][2] * p.z + t[0], a[1][0] * p.x + a[1][1] * p.y + a[1][2] * p.z + t[1],
            a[2][0] * p.x + a[2][1] * p.y + a[2][2] * p.z + t[2]};
  }
  double det() const {
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
  }
  // this = m * this (apply m after the current map)
  void premultiply(const Affine& m) {
    Affine r;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) r.a[i][j] = m.a[i][0] * a[0][j] + m.a[i][1] * a[1][j] + m.a[i][2] * a[2][j];
      r.t[i] = m.a[i][0] * t[0] + m.a[i][1] * t[1] + m.a[i][2] * t[2] + m.t[i];
    }
    *this = r;
  }
};

enum class SpectrumUse { Any, Reflectance, Emission };

struct NamedSpectrum {
  Spectrum s;
  bool from_rgb = false;
};

class Loader;
using SectionFn = void (Loader::*)(const json&, const std::string& path);

// The top-level keys of a scene, in the order they are processed. A new section (signs, routes,
// ...) is one line here plus its member function.
struct Section {
  const char* key;
  bool required;
  SectionFn load;
};

class Loader {
 public:
  Loader(std::string file, std::string base_dir) : file_(std::move(file)), base_(std::move(base_dir)) {}

  Scene run(const json& root);

  // --- sections ---
  void format(const json& j, const std::string& path);
  void name(const json& j, const std::string& path);
  void description(const json& j, const std::string& path);
  void units(const json& j, const std::string& path);
  void spectra(const json& j, const std::string& path);
  void materials(const json& j, const std::string& path);
  void objects(const json& j, const std::string& path);
  void lights(const json& j, const std::string& path);
  void camera(const json& j, const std::string& path);
  void media(const json& j, const std::string& path);

 private:
  [[noreturn]] void fail(const std::string& path, const std::string& msg) const { throw InputError(file_, path, msg); }

  // tinyobjloader reads a vertex coordinate it cannot parse ("nan", "1e999", "0x1p3") as 0 and a
  // missing one as 0, which moves the vertex silently: every `v` line (after leading blanks, as
  // tinyobjloader reads them) needs three finite decimal numbers. Streamed: OBJ files have no size
  // limit; a missing file is left to tinyobjloader's own message.
  void checkObjVertices(const std::string& file, const std::string& path, const std::string& rel) const {
    std::error_code ec;
    if (!std::filesystem::exists(file, ec)) return;
    if (!std::filesystem::is_regular_file(file, ec))
      fail(path, "OBJ '" + rel + "' is not a regular file (a device, FIFO or directory would never be read whole)");
    std::ifstream in(file, std::ios::binary);
    std::string line;
    for (long n = 1; std::getline(in, line); ++n) {
      const size_t at = line.find_first_not_of(" \t");
      if (at == std::string::npos || line.size() < at + 2 || line[at] != 'v' ||
          (line[at + 1] != ' ' && line[at + 1] != '\t'))
        continue;
      std::istringstream words(line.substr(at + 2));
      std::string w;
      for (int k = 0; k < 3; ++k) {
        if (!(words >> w))
          fail(path, "OBJ '" + rel + "' line " + std::to_string(n) + ": a vertex needs three coordinates (x y z)");
        char* end = nullptr;
        const double v = std::strtod(w.c_str(), &end);
        if (end != w.c_str() + w.size() || !std::isfinite(v) || w.find_first_of("xX") != std::string::npos)
          fail(path, "OBJ '" + rel + "' line " + std::to_string(n) + ": vertex coordinate '" + w.substr(0, 40) +
                         "' is not a finite decimal number");
      }
    }
  }

  // --- typed access ---
  void expectObject(const json& j, const std::string& path, const char* what = "an object") const {
    if (!j.is_object()) fail(path, std::string("expected ") + what + ", got " + typeName(j));
  }
  void checkKeys(const json& j, const std::string& path, const std::vector<std::string>& allowed) const {
    for (auto it = j.begin(); it != j.end(); ++it)
      if (std::find(allowed.begin(), allowed.end(), it.key()) == allowed.end())
        fail(path + "/" + escapeJsonPointerKey(it.key()), "unknown field; allowed here: " + joinKeys(allowed));
  }
  const json& required(const json& j, const std::string& path, const std::string& key, const std::string& what) const {
    auto it = j.find(key);
    if (it == j.end()) fail(path + "/" + key, "missing required field (" + what + ")");
    return *it;
  }
  const json* optional(const json& j, const std::string& key) const {
    auto it = j.find(key);
    return it == j.end() ? nullptr : &*it;
  }
  double number(const json& j, const std::string& path) const {
    if (!j.is_number()) fail(path, "expected a number, got " + typeName(j));
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(path, "expected a finite number");
    return v;
  }
  double positive(const json& j, const std::string& path, const std::string& what) const {
    const double v = number(j, path);
    if (!(v > 0)) fail(path, what + " must be > 0, got " + fmt(v));
    return v;
  }
  std::string string(const json& j, const std::string& path) const {
    if (!j.is_string()) fail(path, "expected a string, got " + typeName(j));
    return j.get<std::string>();
  }
  bool boolean(const json& j, const std::string& path) const {
    if (!j.is_boolean()) fail(path, "expected true or false, got " + typeName(j));
    return j.get<bool>();
  }
  int integer(const json& j, const std::string& path, long lo, long hi) const {
    if (!j.is_number_integer()) fail(path, "expected an integer, got " + typeName(j) + (j.is_number() ? " with a fraction" : ""));
    const long long v = j.get<long long>();
    if (v < lo || v > hi) fail(path, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + std::to_string(v));
    return int(v);
  }
  Vec3d vec3(const json& j, const std::string& path) const {
    if (!j.is_array() || j.size() != 3) fail(path, "expected an array of 3 numbers [x, y, z], got " + typeName(j) + (j.is_array() ? " of " + std::to_string(j.size()) : ""));
    return {number(j[0], path + "/0"), number(j[1], path + "/1"), number(j[2], path + "/2")};
  }
  Vec3d direction(const json& j, const std::string& path) const {
    const Vec3d d = vec3(j, path);
    const double l = length(d);
    if (!(l > 0)) fail(path, "expected a non-zero direction vector");
    return d / l;
  }
  // Positions within kMaxSceneCoordinate (1e7 m) of the origin (core/scene.h).
  Vec3 toMetres(const Vec3d& p, const std::string& path) const {
    const Vec3d m = p * unit_;
    for (int a = 0; a < 3; ++a)
      if (!(std::fabs(m[a]) <= kMaxSceneCoordinate))
        fail(path + "/" + std::to_string(a), "coordinate beyond 1e7 m (got " + fmt(m[a]) + " m)");
    return Vec3(m);
  }
  std::string resolve(const std::string& rel, const std::string& path) const {
    fs::path p(rel);
    if (p.is_relative()) p = fs::path(base_) / p;
    std::error_code ec;
    if (!fs::is_regular_file(p, ec))
      fail(path, "file '" + rel + "' not found (looked for " + p.string() + "; relative paths are relative to the scene file)");
    return p.string();
  }

  // The single value column of a CSV spectrum file (when "column" is not given).
  std::string onlyCsvColumn(const std::string& f, const std::string& path) const {
    std::ifstream in(f);
    std::string line;
    while (std::getline(in, line)) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.empty() || line[0] == '#') continue;
      std::vector<std::string> cols;
      std::stringstream ss(line);
      std::string c;
      while (std::getline(ss, c, ',')) {
        const size_t a = c.find_first_not_of(' '), b = c.find_last_not_of(' ');
        cols.push_back(a == std::string::npos ? "" : c.substr(a, b - a + 1));
      }
      if (cols.size() == 2) return cols[1];
      cols.erase(cols.begin());
      fail(path, "the CSV file has " + std::to_string(cols.size()) + " value columns (" + joinKeys(cols) + "): name one with \"column\"");
    }
    fail(path, "the CSV file has no header line");
  }

  // --- pieces ---
  Spectrum spectrum(const json& j, const std::string& path, SpectrumUse use, bool* from_rgb = nullptr) const;
  Spectrum shape(const json& j, const std::string& path) const;  // emission spectrum with photometric() == 1
  Affine transform(const json& j, const std::string& path) const;
  uint32_t materialIndex(const json& j, const std::string& path) const;
  void emission(const json& j, const std::string& path, uint32_t tri_begin, uint32_t tri_count, const std::string& name);

  std::string file_, base_;
  double unit_ = 1.0;  // scene units -> metres
  std::map<std::string, NamedSpectrum> spectra_;
  std::map<std::string, uint32_t> material_index_;
  Scene scene_;
};

const Section kSections[] = {
    {"format", true, &Loader::format},
    {"name", false, &Loader::name},
    {"description", false, &Loader::description},
    {"units", false, &Loader::units},
    {"spectra", false, &Loader::spectra},
    {"materials", false, &Loader::materials},
    {"objects", false, &Loader::objects},
    {"lights", false, &Loader::lights},
    {"camera", false, &Loader::camera},
    {"media", false, &Loader::media},
};

Scene Loader::run(const json& root) {
  expectObject(root, "", "a JSON object at the top level");
  std::vector<std::string> keys;
  for (const Section& s : kSections) keys.push_back(s.key);
  for (auto it = root.begin(); it != root.end(); ++it)
    if (std::find(keys.begin(), keys.end(), it.key()) == keys.end())
      fail("/" + escapeJsonPointerKey(it.key()), "unknown top-level section; allowed: " + joinKeys(keys));
  scene_.file = file_;
  scene_.name = fs::path(file_).stem().string();
  for (const Section& s : kSections) {
    const std::string path = std::string("/") + s.key;
    auto it = root.find(s.key);
    if (it == root.end()) {
      if (s.required) fail(path, std::string("missing required section (\"format\": \"smokevis-scene/1\")"));
      continue;
    }
    (this->*s.load)(*it, path);
  }
  return std::move(scene_);
}

void Loader::format(const json& j, const std::string& path) {
  const std::string f = string(j, path);
  if (f != "smokevis-scene/1") fail(path, "unsupported format '" + f + "'; this build reads \"smokevis-scene/1\"");
}

void Loader::name(const json& j, const std::string& path) { scene_.name = string(j, path); }

void Loader::description(const json& j, const std::string& path) { string(j, path); }

void Loader::units(const json& j, const std::string& path) {
  const std::string u = string(j, path);
  if (u == "m") unit_ = 1.0;
  else if (u == "mm") unit_ = 1e-3;
  else fail(path, "expected \"m\" or \"mm\", got \"" + u + "\"");
  scene_.units_to_metres = unit_;
}

// --- spectra -------------------------------------------------------------------------------------

Spectrum Loader::spectrum(const json& j, const std::string& path, SpectrumUse use, bool* from_rgb) const {
  if (from_rgb) *from_rgb = false;
  Spectrum s;
  if (j.is_string()) {
    const std::string n = j.get<std::string>();
    auto it = spectra_.find(n);
    if (it == spectra_.end()) {
      std::vector<std::string> names;
      for (auto& [k, v] : spectra_) names.push_back(k);
      fail(path, "unknown spectrum '" + n + "'; defined in /spectra: " + joinKeys(names));
    }
    if (it->second.from_rgb && use == SpectrumUse::Emission)
      fail(path, "spectrum '" + n + "' is given as rgb, which is for reflectances only; use a measured, blackbody or illuminant spectrum for emission");
    if (from_rgb) *from_rgb = it->second.from_rgb;
    s = it->second.s;
  } else if (j.is_object()) {
    static const std::vector<std::string> kinds = {"csv", "table", "constant", "rgb", "blackbody", "illuminant"};
    std::string kind;
    for (const auto& k : kinds)
      if (j.contains(k)) {
        if (!kind.empty()) fail(path, "give exactly one of " + joinKeys(kinds) + " (found both " + kind + " and " + k + ")");
        kind = k;
      }
    if (kind.empty()) fail(path, "expected a spectrum: an object with one of " + joinKeys(kinds) + ", or the name of an entry of /spectra");
    std::vector<std::string> allowed = {kind, "scale"};
    if (kind == "csv") allowed.push_back("column");
    checkKeys(j, path, allowed);
    const std::string kp = path + "/" + kind;
    const json& v = j[kind];
    if (kind == "csv") {
      const std::string f = resolve(string(v, kp), kp);
      const std::string column = optional(j, "column") ? string(j["column"], path + "/column") : onlyCsvColumn(f, kp);
      try {
        s = spectrumFromCsv(f, column);
      } catch (const InputError& e) {
        fail(kp, e.what());
      }
    } else if (kind == "table") {
      expectObject(v, kp, "{\"nm\": [...], \"values\": [...]}");
      checkKeys(v, kp, {"nm", "values"});
      const json& nm = required(v, kp, "nm", "wavelengths in nm");
      const json& val = required(v, kp, "values", "one value per wavelength");
      if (!nm.is_array() || nm.empty()) fail(kp + "/nm", "expected a non-empty array of wavelengths in nm");
      if (!val.is_array() || val.size() != nm.size())
        fail(kp + "/values", "expected an array with as many values as /nm (" + std::to_string(nm.size()) + ")");
      std::vector<double> x, y;
      for (size_t i = 0; i < nm.size(); ++i) {
        x.push_back(number(nm[i], kp + "/nm/" + std::to_string(i)));
        y.push_back(number(val[i], kp + "/values/" + std::to_string(i)));
        if (i > 0 && !(x[i] > x[i - 1])) fail(kp + "/nm/" + std::to_string(i), "wavelengths must increase strictly");
      }
      s = spectrumFromTable(x, y, true);
    } else if (kind == "constant") {
      s = Spectrum(float(number(v, kp)));
    } else if (kind == "rgb") {
      if (use == SpectrumUse::Emission) fail(kp, "rgb is for reflectances only; give emission as a measured, blackbody or illuminant spectrum");
      const Vec3d c = vec3(v, kp);
      for (int i = 0; i < 3; ++i)
        if (c[i] < 0 || c[i] > 1) fail(kp + "/" + std::to_string(i), "rgb components must be in [0, 1], got " + fmt(c[i]));
      s = reflectanceFromRGB(float(c.x), float(c.y), float(c.z));
      if (from_rgb) *from_rgb = true;
    } else if (kind == "blackbody") {
      const double t = number(v, kp);
      if (!(t >= 100 && t <= 1e6)) fail(kp, "blackbody temperature in kelvin must be in [100, 1e6], got " + fmt(t));
      s = blackbody(t);
    } else {  // illuminant
      const std::string n = string(v, kp);
      if (n == "D65") s = illuminantD65();
      else if (n == "A") s = illuminantA();
      else fail(kp, "expected \"D65\" or \"A\", got \"" + n + "\"");
    }
    if (const json* sc = optional(j, "scale")) {
      const double f = number(*sc, path + "/scale");
      if (f < 0) fail(path + "/scale", "scale must be >= 0, got " + fmt(f));
      s *= float(f);
    }
  } else {
    fail(path, "expected a spectrum (an object such as {\"constant\": 0.5}, or the name of an entry of /spectra), got " + typeName(j));
  }
  if (!s.isFinite()) fail(path, "spectrum has non-finite values");
  for (int b = 0; b < kSpectrumBands; ++b)
    if (s[b] < 0) fail(path, "spectrum must be >= 0 everywhere; band " + fmt(bandCenter(b)) + " nm is " + fmt(s[b]));
  if (use == SpectrumUse::Reflectance)
    for (int b = 0; b < kSpectrumBands; ++b)
      if (s[b] > 1) fail(path, "reflectance must be within [0, 1]; band " + fmt(bandCenter(b)) + " nm is " + fmt(s[b]));
  return s;
}

Spectrum Loader::shape(const json& j, const std::string& path) const {
  const Spectrum s = spectrum(j, path, SpectrumUse::Emission);
  const double y = photometric(s);
  if (!(y > 0)) fail(path, "emission spectrum has no visible power (photometric value 0); it cannot be scaled to a photometric quantity");
  return s * float(1.0 / y);
}

void Loader::spectra(const json& j, const std::string& path) {
  expectObject(j, path, "an object {name: spectrum, ...}");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string p = path + "/" + escapeJsonPointerKey(it.key());
    if (it->is_string()) fail(p, "a named spectrum must be defined directly (csv, table, constant, rgb, blackbody, illuminant), not by another name");
    NamedSpectrum ns;
    ns.s = spectrum(*it, p, SpectrumUse::Any, &ns.from_rgb);
    spectra_[it.key()] = ns;
  }
}

void Loader::materials(const json& j, const std::string& path) {
  expectObject(j, path, "an object {name: {\"reflectance\": spectrum}, ...}");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string p = path + "/" + escapeJsonPointerKey(it.key());
    expectObject(*it, p, "a material {\"reflectance\": spectrum}");
    checkKeys(*it, p, {"reflectance"});
    Material m;
    m.name = it.key();
    m.reflectance = spectrum(required(*it, p, "reflectance", "Lambertian reflectance spectrum in [0,1]"), p + "/reflectance", SpectrumUse::Reflectance);
    material_index_[m.name] = uint32_t(scene_.materials.size());
    scene_.materials.push_back(m);
  }
}

uint32_t Loader::materialIndex(const json& j, const std::string& path) const {
  const std::string n = string(j, path);
  auto it = material_index_.find(n);
  if (it == material_index_.end()) {
    std::vector<std::string> names;
    for (auto& [k, v] : material_index_) names.push_back(k);
    fail(path, "unknown material '" + n + "'; defined in /materials: " + joinKeys(names));
  }
  return it->second;
}

// --- geometry ------------------------------------------------------------------------------------

Affine Loader::transform(const json& j, const std::string& path) const {
  expectObject(j, path, "a transform object");
  checkKeys(j, path, {"matrix", "translate", "rotate", "scale"});
  Affine m;
  if (const json* mj = optional(j, "matrix")) {
    const std::string mp = path + "/matrix";
    if (j.size() != 1) fail(mp, "\"matrix\" cannot be combined with translate/rotate/scale");
    if (!mj->is_array() || mj->size() != 4) fail(mp, "expected a 4x4 matrix as 4 rows of 4 numbers (row-major, p' = M p)");
    double r[4][4];
    for (int i = 0; i < 4; ++i) {
      const json& row = (*mj)[i];
      if (!row.is_array() || row.size() != 4) fail(mp + "/" + std::to_string(i), "expected a row of 4 numbers");
      for (int k = 0; k < 4; ++k) r[i][k] = number(row[k], mp + "/" + std::to_string(i) + "/" + std::to_string(k));
    }
    if (r[3][0] != 0 || r[3][1] != 0 || r[3][2] != 0 || r[3][3] != 1)
      fail(mp + "/3", "the last row must be [0, 0, 0, 1] (affine transforms only)");
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) m.a[i][k] = r[i][k];
      m.t[i] = r[i][3];
    }
  } else {
    if (const json* sj = optional(j, "scale")) {  // applied first
      const std::string sp = path + "/scale";
      Vec3d s = sj->is_array() ? vec3(*sj, sp) : [&] { const double v = number(*sj, sp); return Vec3d(v, v, v); }();
      for (int i = 0; i < 3; ++i)
        if (s[i] == 0) fail(sp, "scale factors must be non-zero");
      Affine a;
      for (int i = 0; i < 3; ++i) a.a[i][i] = s[i];
      m.premultiply(a);
    }
    if (const json* rj = optional(j, "rotate")) {  // then the rotation(s), in the order listed
      const std::string rp = path + "/rotate";
      std::vector<std::pair<const json*, std::string>> rots;
      if (rj->is_array()) {
        for (size_t i = 0; i < rj->size(); ++i) rots.push_back({&(*rj)[i], rp + "/" + std::to_string(i)});
      } else {
        rots.push_back({rj, rp});
      }
      for (auto& [r, p] : rots) {
        expectObject(*r, p, "{\"axis\": [x, y, z], \"degrees\": angle}");
        checkKeys(*r, p, {"axis", "degrees"});
        const Vec3d u = direction(required(*r, p, "axis", "rotation axis"), p + "/axis");
        const double th = number(required(*r, p, "degrees", "rotation angle in degrees, counter-clockwise about the axis"), p + "/degrees") * kPiD / 180.0;
        const double c = std::cos(th), s = std::sin(th), C = 1 - c;  // Rodrigues' rotation formula
        Affine a;
        a.a[0][0] = c + u.x * u.x * C;       a.a[0][1] = u.x * u.y * C - u.z * s; a.a[0][2] = u.x * u.z * C + u.y * s;
        a.a[1][0] = u.y * u.x * C + u.z * s; a.a[1][1] = c + u.y * u.y * C;       a.a[1][2] = u.y * u.z * C - u.x * s;
        a.a[2][0] = u.z * u.x * C - u.y * s; a.a[2][1] = u.z * u.y * C + u.x * s; a.a[2][2] = c + u.z * u.z * C;
        m.premultiply(a);
      }
    }
    if (const json* tj = optional(j, "translate")) {  // last
      Affine a;
      const Vec3d t = vec3(*tj, path + "/translate");
      a.t[0] = t.x; a.t[1] = t.y; a.t[2] = t.z;
      m.premultiply(a);
    }
  }
  const double d = m.det();
  if (!std::isfinite(d) || std::abs(d) < 1e-12) fail(path, "transform is singular (determinant " + fmt(d) + ")");
  return m;
}

void Loader::objects(const json& j, const std::string& path) {
  if (!j.is_array()) fail(path, "expected an array of objects, got " + typeName(j));
  for (size_t oi = 0; oi < j.size(); ++oi) {
    const std::string p = path + "/" + std::to_string(oi);
    const json& o = j[oi];
    expectObject(o, p, "an object {\"type\": \"quad\" | \"triangles\" | \"obj\", ...}");
    const std::string type = string(required(o, p, "type", "\"quad\", \"triangles\" or \"obj\""), p + "/type");
    std::vector<std::string> allowed = {"type", "name", "material", "transform", "emission"};
    if (type == "quad") allowed.push_back("vertices");
    else if (type == "triangles") allowed.insert(allowed.end(), {"vertices", "indices"});
    else if (type == "obj") allowed.push_back("file");
    else fail(p + "/type", "unknown object type '" + type + "'; expected \"quad\", \"triangles\" or \"obj\"");
    checkKeys(o, p, allowed);

    const std::string name = optional(o, "name") ? string(o["name"], p + "/name") : type + "#" + std::to_string(oi);
    Affine xf;
    if (const json* t = optional(o, "transform")) xf = transform(*t, p + "/transform");
    const bool flip = xf.det() < 0;  // mirroring: keep the front side (winding) consistent
    const uint32_t object_id = uint32_t(scene_.object_names.size());
    const int32_t light_id = optional(o, "emission") ? int32_t(scene_.lights.size()) : -1;
    std::optional<uint32_t> default_material;
    if (const json* m = optional(o, "material")) default_material = materialIndex(*m, p + "/material");
    else if (type != "obj") fail(p + "/material", "missing required field (name of an entry of /materials)");

    std::vector<Vec3d> pts;  // scene units, before transform
    std::vector<Triangle> tris;
    std::vector<uint32_t> mats;
    auto vertexList = [&](const json& vj, const std::string& vp, size_t exact) {
      if (!vj.is_array() || (exact && vj.size() != exact) || (!exact && vj.size() < 3))
        fail(vp, exact ? "expected " + std::to_string(exact) + " vertices [[x,y,z], ...]"
                       : "expected an array of at least 3 vertices [[x,y,z], ...]");
      for (size_t i = 0; i < vj.size(); ++i) pts.push_back(vec3(vj[i], vp + "/" + std::to_string(i)));
    };

    if (type == "quad") {
      vertexList(required(o, p, "vertices", "4 vertices, counter-clockwise seen from the front"), p + "/vertices", 4);
      tris = {Triangle{{0, 1, 2}}, Triangle{{0, 2, 3}}};
      mats.assign(2, *default_material);
    } else if (type == "triangles") {
      vertexList(required(o, p, "vertices", "vertex positions"), p + "/vertices", 0);
      const json& ij = required(o, p, "indices", "flat vertex index list, 3 per triangle");
      const std::string ip = p + "/indices";
      if (!ij.is_array() || ij.empty() || ij.size() % 3 != 0)
        fail(ip, "expected a flat array of vertex indices, 3 per triangle (counter-clockwise seen from the front)");
      for (size_t i = 0; i < ij.size(); i += 3) {
        Triangle t;
        for (int k = 0; k < 3; ++k) t.v[k] = uint32_t(integer(ij[i + k], ip + "/" + std::to_string(i + k), 0, long(pts.size()) - 1));
        tris.push_back(t);
      }
      mats.assign(tris.size(), *default_material);
    } else {  // obj
      const std::string fp = p + "/file";
      const std::string rel = string(required(o, p, "file", "path of a Wavefront OBJ file"), fp);
      const std::string f = resolve(rel, fp);
      checkObjVertices(f, fp, rel);
      tinyobj::ObjReader reader;
      tinyobj::ObjReaderConfig cfg;
      cfg.triangulate = true;
      cfg.vertex_color = false;
      if (!reader.ParseFromFile(f, cfg)) fail(fp, "cannot read OBJ file '" + rel + "': " + reader.Error());
      const auto& attrib = reader.GetAttrib();
      const auto& objmats = reader.GetMaterials();
      for (size_t i = 0; i + 2 < attrib.vertices.size(); i += 3)
        pts.push_back({attrib.vertices[i], attrib.vertices[i + 1], attrib.vertices[i + 2]});
      for (const auto& shape : reader.GetShapes()) {
        const auto& m = shape.mesh;
        for (size_t fi = 0; fi < m.num_face_vertices.size(); ++fi) {
          if (m.num_face_vertices[fi] != 3) fail(fp, "OBJ '" + rel + "': face could not be triangulated");
          Triangle t;
          for (int k = 0; k < 3; ++k) {
            const int vi = m.indices[3 * fi + k].vertex_index;
            if (vi < 0 || size_t(vi) >= pts.size()) fail(fp, "OBJ '" + rel + "': vertex index out of range");
            t.v[k] = uint32_t(vi);
          }
          const int mid = fi < m.material_ids.size() ? m.material_ids[fi] : -1;
          uint32_t mat;
          if (mid >= 0 && size_t(mid) < objmats.size()) {
            const std::string& mn = objmats[mid].name;
            auto it = material_index_.find(mn);
            if (it == material_index_.end())
              fail(fp, "OBJ '" + rel + "' (shape '" + shape.name + "') uses material '" + mn +
                           "', which is not defined in /materials (OBJ material names must name scene materials)");
            mat = it->second;
          } else {
            if (!default_material)
              fail(p + "/material", "OBJ '" + rel + "' has faces without a material (shape '" + shape.name + "'): give a default \"material\"");
            mat = *default_material;
          }
          tris.push_back(t);
          mats.push_back(mat);
        }
      }
      if (tris.empty()) fail(fp, "OBJ '" + rel + "' has no faces");
    }

    // Transform, convert to metres, validate, append.
    std::vector<Vec3> world(pts.size());
    std::vector<Vec3d> worldd(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) {
      worldd[i] = xf.apply(pts[i]) * unit_;
      world[i] = Vec3(worldd[i]);
      for (int a = 0; a < 3; ++a)
        if (!(std::fabs(worldd[i][a]) <= kMaxSceneCoordinate))
          fail(p, "vertex " + std::to_string(i) + " is beyond 1e7 m of the origin after the transform (" + fmt(worldd[i][a]) + " m)");
    }
    std::vector<Triangle> keep;
    std::vector<uint32_t> keep_mats;
    size_t dropped = 0;
    for (size_t ti = 0; ti < tris.size(); ++ti) {
      Triangle t = tris[ti];
      if (flip) std::swap(t.v[1], t.v[2]);
      const Vec3d& a = worldd[t.v[0]];
      const Vec3d& b = worldd[t.v[1]];
      const Vec3d& c = worldd[t.v[2]];
      const double area2 = length(cross(b - a, c - a));
      const double edge2 = std::max({lengthSquared(b - a), lengthSquared(c - b), lengthSquared(a - c)});
      const Vec3 fn = cross(world[t.v[1]] - world[t.v[0]], world[t.v[2]] - world[t.v[0]]);
      const bool degenerate = !(area2 > 1e-7 * edge2) || !(length(fn) > 0);
      if (degenerate) {
        if (type == "quad") fail(p + "/vertices", "quad has zero area (collinear or repeated vertices)");
        if (type == "triangles") fail(p + "/indices/" + std::to_string(3 * ti), "triangle " + std::to_string(ti) + " has zero area");
        ++dropped;
        continue;
      }
      keep.push_back(t);
      keep_mats.push_back(mats[ti]);
    }
    if (type == "quad") {
      const Vec3d n0 = cross(worldd[1] - worldd[0], worldd[2] - worldd[0]);
      const Vec3d n1 = cross(worldd[2] - worldd[0], worldd[3] - worldd[0]);
      if (!(dot(n0, n1) > 0))
        fail(p + "/vertices", "quad folds over itself (its two triangles face opposite ways): give the vertices in order around the quad");
    }
    if (keep.empty()) fail(p, "object has no triangle with non-zero area");
    if (dropped) spdlog::warn("{}: {}: dropped {} zero-area triangles of OBJ", file_, p, dropped);

    const uint32_t base = uint32_t(scene_.mesh.positions.size());
    const uint32_t first = uint32_t(scene_.mesh.triangles.size());
    scene_.mesh.positions.insert(scene_.mesh.positions.end(), world.begin(), world.end());
    for (size_t ti = 0; ti < keep.size(); ++ti) {
      Triangle t = keep[ti];
      for (auto& i : t.v) i += base;
      scene_.mesh.triangles.push_back(t);
      scene_.mesh.material.push_back(keep_mats[ti]);
      scene_.mesh.light.push_back(light_id);
      scene_.mesh.object.push_back(object_id);
    }
    scene_.object_names.push_back(name);
    if (light_id >= 0) emission(o["emission"], p + "/emission", first, uint32_t(keep.size()), name);
  }
}

// Area emitter on an object: one-sided Lambertian (front = geometric normal) unless two_sided.
//   radiance:  L = radiance_scale * spectrum                                 [W m^-2 sr^-1 nm^-1]
//   luminance: L = Lv * s / photometric(s)                                   (Lv in cd/m^2)
//   flux:      Lv = Phi / (pi A)  (one-sided),  Phi / (2 pi A)  (two-sided)  (Phi in lm, A in m^2)
void Loader::emission(const json& j, const std::string& path, uint32_t tri_begin, uint32_t tri_count, const std::string& name) {
  expectObject(j, path, "an emission object");
  checkKeys(j, path, {"spectrum", "radiance_scale", "luminance", "flux", "two_sided"});
  int modes = 0;
  for (const char* k : {"radiance_scale", "luminance", "flux"}) modes += j.contains(k) ? 1 : 0;
  if (modes > 1) fail(path, "give at most one of radiance_scale, luminance (cd/m^2) and flux (lm)");
  Light l;
  l.kind = LightKind::Area;
  l.name = name;
  l.tri_begin = tri_begin;
  l.tri_count = tri_count;
  double area = 0;
  for (uint32_t t = tri_begin; t < tri_begin + tri_count; ++t) area += double(scene_.mesh.area(t));
  l.area = float(area);
  if (const json* ts = optional(j, "two_sided")) l.two_sided = boolean(*ts, path + "/two_sided");
  const json& sj = required(j, path, "spectrum", "emission spectrum (absolute with radiance_scale, relative with luminance/flux)");
  const std::string sp = path + "/spectrum";
  if (j.contains("luminance")) {
    const double lv = positive(j["luminance"], path + "/luminance", "luminance (cd/m^2)");
    l.spectrum = shape(sj, sp) * float(lv);
  } else if (j.contains("flux")) {
    const double phi = positive(j["flux"], path + "/flux", "luminous flux (lm)");
    const double lv = phi / ((l.two_sided ? 2.0 : 1.0) * kPiD * area);
    l.spectrum = shape(sj, sp) * float(lv);
  } else {
    double scale = 1.0;
    if (const json* rs = optional(j, "radiance_scale")) scale = positive(*rs, path + "/radiance_scale", "radiance_scale");
    l.spectrum = spectrum(sj, sp, SpectrumUse::Emission) * float(scale);
    if (l.spectrum.isBlack()) fail(sp, "emission spectrum is zero everywhere");
  }
  if (!l.spectrum.isFinite()) fail(path, "emitted radiance is not finite (check the values and the object's area)");
  if (!(photometric(l.spectrum) <= kMaxLightAmount))
    fail(path, "luminance " + fmt(photometric(l.spectrum)) + " cd/m2 is beyond 1e12 (the sun's disc is 1.6e9)");
  scene_.lights.push_back(l);
}

// --- lights --------------------------------------------------------------------------------------

void Loader::lights(const json& j, const std::string& path) {
  if (!j.is_array()) fail(path, "expected an array of lights, got " + typeName(j));
  for (size_t li = 0; li < j.size(); ++li) {
    const std::string p = path + "/" + std::to_string(li);
    const json& o = j[li];
    expectObject(o, p, "a light {\"type\": \"point\" | \"spot\" | \"sun\" | \"directional\", ...}");
    const std::string type = string(required(o, p, "type", "\"point\", \"spot\", \"sun\" or \"directional\""), p + "/type");
    Light l;
    l.name = optional(o, "name") ? string(o["name"], p + "/name") : type + "#" + std::to_string(li);
    if (type == "point") {
      checkKeys(o, p, {"type", "name", "position", "intensity", "flux", "spectrum"});
      l.kind = LightKind::Point;
      l.position = toMetres(vec3(required(o, p, "position", "[x, y, z]"), p + "/position"), p + "/position");
      if (o.contains("intensity") == o.contains("flux"))
        fail(p + "/intensity", "give exactly one of \"intensity\" (cd) and \"flux\" (lm; I = flux / 4 pi)");
      if (o.contains("flux"))
        l.intensity_cd = positive(o["flux"], p + "/flux", "luminous flux (lm)") / (4 * kPiD);
      else
        l.intensity_cd = positive(o["intensity"], p + "/intensity", "intensity (cd)");
      l.spectrum = shape(required(o, p, "spectrum", "relative spectral distribution"), p + "/spectrum");
      l.frame = Frame::fromZ({0, 0, 1});
    } else if (type == "spot") {
      checkKeys(o, p, {"type", "name", "position", "aim", "direction", "c0_direction", "intensity", "ies", "flux", "cone", "spectrum"});
      l.kind = LightKind::Spot;
      l.position = toMetres(vec3(required(o, p, "position", "[x, y, z]"), p + "/position"), p + "/position");
      Vec3d axis;
      if (o.contains("aim") == o.contains("direction"))
        fail(p + "/aim", "give exactly one of \"aim\" (a point the photometric axis goes through) and \"direction\" (of the axis)");
      if (o.contains("aim")) {
        const Vec3d a = vec3(o["aim"], p + "/aim") * unit_;
        const Vec3d d = a - Vec3d(l.position);
        if (!(length(d) > 1e-9 * std::max(1.0, length(a)))) fail(p + "/aim", "aim point coincides with the position");
        axis = d / length(d);
      } else {
        axis = direction(o["direction"], p + "/direction");
      }
      // Luminaire frame: frame.z = -nadir = -axis; frame.x = C = 0 plane direction.
      const Vec3d z = -axis;
      Vec3d c0;
      if (const json* cj = optional(o, "c0_direction")) {
        c0 = direction(*cj, p + "/c0_direction");
        c0 = c0 - z * dot(c0, z);
        if (!(length(c0) > 1e-6)) fail(p + "/c0_direction", "C = 0 direction must not be parallel to the photometric axis");
      } else {  // default: world +x projected, or +y when the axis is along x
        c0 = std::abs(z.x) < 0.99 ? Vec3d(1, 0, 0) : Vec3d(0, 1, 0);
        c0 = c0 - z * dot(c0, z);
      }
      c0 = c0 / length(c0);
      l.frame.z = Vec3(z);
      l.frame.x = Vec3(c0);
      l.frame.y = Vec3(cross(z, c0));
      if (const json* ij = optional(o, "ies")) {
        if (o.contains("intensity")) fail(p + "/intensity", "an IES spot takes its candela values from the file; remove \"intensity\"");
        const std::string f = resolve(string(*ij, p + "/ies"), p + "/ies");
        try {
          l.ies = loadIes(f);
        } catch (const InputError& e) {
          fail(p + "/ies", e.what());
        }
        if (const json* fj = optional(o, "flux")) {  // rescale (e.g. relative photometry) to this total flux
          const double phi = positive(*fj, p + "/flux", "luminous flux (lm)");
          if (!(l.ies->total_lumens > 0)) fail(p + "/ies", "the IES distribution emits no light; it cannot be scaled to a flux");
          auto scaled = std::make_shared<IesProfile>(*l.ies);
          const double k = phi / l.ies->total_lumens;
          for (auto& row : scaled->candela)
            for (double& c : row) c *= k;
          scaled->total_lumens = phi;
          l.ies = scaled;
        }
        l.intensity_cd = l.ies->maxCandela();
      } else {
        if (o.contains("flux")) fail(p + "/flux", "flux scales an IES distribution; a cone spot takes \"intensity\" (cd on the axis)");
        l.intensity_cd = positive(required(o, p, "intensity", "luminous intensity on the axis in cd (or an \"ies\" file)"), p + "/intensity", "intensity (cd)");
        if (!o.contains("cone")) fail(p + "/cone", "a spot without an IES file needs a cone {\"inner\": deg, \"outer\": deg}");
      }
      if (const json* cj = optional(o, "cone")) {
        const std::string cp = p + "/cone";
        expectObject(*cj, cp, "{\"inner\": degrees, \"outer\": degrees}");
        checkKeys(*cj, cp, {"inner", "outer"});
        const double in = number(required(*cj, cp, "inner", "half-angle of full intensity, degrees"), cp + "/inner");
        const double out = number(required(*cj, cp, "outer", "half-angle where intensity reaches 0, degrees"), cp + "/outer");
        if (!(out > 0 && out <= 180)) fail(cp + "/outer", "outer half-angle must be in (0, 180] degrees, got " + fmt(out));
        if (!(in >= 0 && in <= out)) fail(cp + "/inner", "inner half-angle must be in [0, outer] degrees, got " + fmt(in));
        l.cos_inner = float(std::cos(in * kPiD / 180));
        l.cos_outer = float(std::cos(out * kPiD / 180));
      }
      l.spectrum = shape(required(o, p, "spectrum", "relative spectral distribution"), p + "/spectrum");
    } else if (type == "sun" || type == "directional") {
      checkKeys(o, p, {"type", "name", "direction", "illuminance", "spectrum"});
      l.kind = LightKind::Directional;
      l.direction = Vec3(direction(required(o, p, "direction", "direction the light travels [x, y, z]"), p + "/direction"));
      const double e = positive(required(o, p, "illuminance", "illuminance in lux on a plane normal to the beam"), p + "/illuminance", "illuminance (lx)");
      l.spectrum = shape(required(o, p, "spectrum", "relative spectral distribution"), p + "/spectrum") * float(e);
    } else {
      fail(p + "/type", "unknown light type '" + type + "'; expected \"point\", \"spot\", \"sun\" or \"directional\" (area lights are objects with \"emission\")");
    }
    // Amounts beyond any real source overflow single precision in the light's terms (black images).
    if (!(l.intensity_cd <= kMaxLightAmount))
      fail(p, "intensity " + fmt(l.intensity_cd) + " cd is beyond 1e12 (a lighthouse is ~1e7 cd)");
    if (l.kind == LightKind::Directional && !(photometric(l.spectrum) <= kMaxLightAmount))
      fail(p + "/illuminance", "illuminance beyond 1e12 lx (sunlight is ~1e5 lx)");
    scene_.lights.push_back(l);
  }
}

void Loader::camera(const json& j, const std::string& path) {
  expectObject(j, path, "a camera object");
  checkKeys(j, path, {"position", "look_at", "up", "vfov", "width", "height"});
  Camera c;
  const Vec3d pos = vec3(required(j, path, "position", "[x, y, z]"), path + "/position");
  const Vec3d at = vec3(required(j, path, "look_at", "[x, y, z] point looked at"), path + "/look_at");
  const Vec3d up = optional(j, "up") ? vec3(j["up"], path + "/up") : Vec3d(0, 1, 0);
  const Vec3d fwd = at - pos;
  if (!(length(fwd) > 1e-9 * std::max({1.0, length(pos), length(at)}))) fail(path + "/look_at", "look_at must differ from position");
  if (!(length(up) > 0)) fail(path + "/up", "up must be a non-zero vector");
  if (!(length(cross(normalize(fwd), normalize(up))) > 1e-3)) fail(path + "/up", "up must not be parallel to the view direction (look_at - position)");
  const double vfov = number(required(j, path, "vfov", "vertical field of view in degrees"), path + "/vfov");
  if (!(vfov > 0 && vfov < 180)) fail(path + "/vfov", "vertical field of view must be in (0, 180) degrees, got " + fmt(vfov));
  c.position = toMetres(pos, path + "/position");
  c.look_at = toMetres(at, path + "/look_at");
  c.up = Vec3(normalize(up));
  c.vfov_degrees = float(vfov);
  if (const json* w = optional(j, "width")) c.width = integer(*w, path + "/width", 1, 65536);
  if (const json* h = optional(j, "height")) c.height = integer(*h, path + "/height", 1, 65536);
  if (double(c.width) * c.height > double(1 << 26))
    fail(path + "/width", "width x height must be at most 67108864 pixels (8192 x 8192), got " + std::to_string(c.width) + " x " + std::to_string(c.height));
  scene_.camera = c;
}

void Loader::media(const json& j, const std::string& path) {
  if (!j.is_array()) fail(path, "expected an array of media, got " + typeName(j));
  loadMediaSection(j, file_, base_, scene_);
}


}  // namespace

Scene loadSceneFromString(const std::string& text, const std::string& base_dir, const std::string& file) {
  json root;
  try {
    root = parseJsonRejectingDuplicates(text, file);
  } catch (const json::exception& e) {  // parse_error, or out_of_range 406 (number overflow)
    std::string msg = e.what();
    const size_t k = msg.find("] ");
    if (k != std::string::npos) msg = msg.substr(k + 2);
    throw InputError(file, "", "invalid JSON: " + msg);
  }
  Loader loader(file, base_dir.empty() ? "." : base_dir);
  return loader.run(root);
}

Scene loadScene(const std::string& path) {
  const std::string text = readInputFile(path, "the scene file");
  const fs::path parent = fs::path(path).parent_path();
  return loadSceneFromString(text, parent.empty() ? "." : parent.string(), path);
}

}  // namespace smokevis
