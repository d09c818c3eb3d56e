#include "core/media_loader.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>

#include "core/error.h"
#include "core/media.h"

// The scene JSON's "media" array (docs/media-format.md). Each entry becomes one Medium
// (core/media.h); the scene loader calls this after "objects", so "mesh" can name an object.

namespace smokevis {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

struct Ctx {
  const std::string& file;
  const std::string& base;
  [[noreturn]] void fail(const std::string& path, const std::string& msg) const { throw InputError(file, path, msg); }

  std::string resolve(const std::string& p) const {
    const fs::path fp(p);
    return fp.is_absolute() || base.empty() ? fp.string() : (fs::path(base) / fp).string();
  }
  double number(const json& j, const std::string& path) const {
    if (!j.is_number()) fail(path, "expected a number, got " + std::string(j.type_name()));
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(path, "expected a finite number");
    return v;
  }
  double nonNegative(const json& j, const std::string& path) const {
    const double v = number(j, path);
    if (v < 0) fail(path, "expected a number >= 0, got " + std::to_string(v));
    return v;
  }
  std::string string(const json& j, const std::string& path) const {
    if (!j.is_string()) fail(path, "expected a string, got " + std::string(j.type_name()));
    return j.get<std::string>();
  }
  Vec3 vec3(const json& j, const std::string& path) const {
    if (!j.is_array() || j.size() != 3) fail(path, "expected [x, y, z] in metres");
    return Vec3(float(number(j[0], path + "/0")), float(number(j[1], path + "/1")), float(number(j[2], path + "/2")));
  }
  void checkKeys(const json& j, const std::string& path, const std::vector<std::string>& allowed) const {
    for (auto it = j.begin(); it != j.end(); ++it)
      if (std::find(allowed.begin(), allowed.end(), it.key()) == allowed.end()) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(path + "/" + it.key(), "unknown field; allowed: " + list);
      }
  }
  // Spectrum spec (same forms as the scene format's spectra, without names of /spectra): a number,
  // {"constant": c}, {"table": {"nm": [...], "values": [...]}}, {"csv": file, "column": c},
  // {"blackbody": K}; each object may carry "scale".
  Spectrum spectrum(const json& j, const std::string& path) const {
    if (j.is_number()) return Spectrum(float(number(j, path)));
    if (!j.is_object()) fail(path, "expected a number or a spectrum object ({\"constant\": c}, {\"table\": ...}, {\"csv\": ...}, {\"blackbody\": K})");
    Spectrum s;
    if (j.contains("constant")) {
      checkKeys(j, path, {"constant", "scale"});
      s = Spectrum(float(number(j["constant"], path + "/constant")));
    } else if (j.contains("table")) {
      checkKeys(j, path, {"table", "scale"});
      const json& t = j["table"];
      if (!t.is_object() || !t.contains("nm") || !t.contains("values") || !t["nm"].is_array() ||
          !t["values"].is_array() || t["nm"].size() != t["values"].size() || t["nm"].empty())
        fail(path + "/table", "expected {\"nm\": [...], \"values\": [...]} with as many values as wavelengths");
      std::vector<double> nm, v;
      for (size_t i = 0; i < t["nm"].size(); ++i) {
        nm.push_back(number(t["nm"][i], path + "/table/nm/" + std::to_string(i)));
        v.push_back(number(t["values"][i], path + "/table/values/" + std::to_string(i)));
        if (i > 0 && !(nm[i] > nm[i - 1])) fail(path + "/table/nm/" + std::to_string(i), "wavelengths must increase strictly");
      }
      s = spectrumFromTable(nm, v, true);
    } else if (j.contains("csv")) {
      checkKeys(j, path, {"csv", "column", "scale"});
      if (!j.contains("column")) fail(path + "/column", "missing: the CSV column to read");
      try {
        s = spectrumFromCsv(resolve(string(j["csv"], path + "/csv")), string(j["column"], path + "/column"));
      } catch (const InputError& e) {
        fail(path + "/csv", e.what());
      }
    } else if (j.contains("blackbody")) {
      checkKeys(j, path, {"blackbody", "scale"});
      const double T = number(j["blackbody"], path + "/blackbody");
      if (!(T >= 100 && T <= 1e6)) fail(path + "/blackbody", "temperature in kelvin must be in [100, 1e6]");
      s = blackbody(T);
    } else {
      fail(path, "expected one of constant, table, csv, blackbody");
    }
    if (j.contains("scale")) s *= float(nonNegative(j["scale"], path + "/scale"));
    return s;
  }
};

// {"vdb": file, "grid": name} -> keyframe
MediumKeyframe gridRef(const Ctx& c, const json& j, const std::string& path, const std::string& default_grid, float time) {
  if (!j.is_object() || !j.contains("vdb"))
    c.fail(path, "expected {\"vdb\": \"file.vdb\", \"grid\": \"" + default_grid + "\"}");
  c.checkKeys(j, path, {"vdb", "grid", "time"});
  const std::string file = c.resolve(c.string(j["vdb"], path + "/vdb"));
  const std::string grid = j.contains("grid") ? c.string(j["grid"], path + "/grid") : default_grid;
  try {
    return Medium::readKeyframe(file, grid, time);
  } catch (const InputError& e) {
    c.fail(path, e.what());
  }
}

std::vector<Vec3> objectTriangles(const Ctx& c, const Scene& scene, const std::string& object, const std::string& path) {
  const auto it = std::find(scene.object_names.begin(), scene.object_names.end(), object);
  if (it == scene.object_names.end()) {
    std::string names;
    for (const auto& n : scene.object_names) names += (names.empty() ? "" : ", ") + n;
    c.fail(path, "no object named '" + object + "' (objects: " + (names.empty() ? "none" : names) + ")");
  }
  const uint32_t id = uint32_t(it - scene.object_names.begin());
  std::vector<Vec3> corners;
  const TriangleMesh& m = scene.mesh;
  for (size_t t = 0; t < m.triangles.size(); ++t)
    if (m.object[t] == id)
      for (int k = 0; k < 3; ++k) corners.push_back(m.positions[m.triangles[t].v[k]]);
  if (corners.size() < 12) c.fail(path, "object '" + object + "' is not a closed mesh (fewer than 4 triangles)");
  return corners;
}

std::shared_ptr<Medium> loadMedium(const Ctx& c, const json& j, const std::string& path, const Scene& scene) {
  if (!j.is_object()) c.fail(path, "expected a medium object");
  c.checkKeys(j, path,
              {"name", "bounds", "mesh", "extinction", "soot_density", "keyframes", "quantity", "mass_extinction",
               "spectral_exponent", "reference_wavelength", "albedo", "g", "emission", "majorant_super_voxel"});
  const std::string name = j.contains("name") ? c.string(j["name"], path + "/name") : "medium";
  int sources = int(j.contains("extinction")) + int(j.contains("soot_density")) + int(j.contains("keyframes"));
  if (sources != 1) c.fail(path, "give exactly one of \"extinction\", \"soot_density\" or \"keyframes\"");
  if (j.contains("bounds") && j.contains("mesh")) c.fail(path, "give \"bounds\" or \"mesh\", not both");

  Bounds3 box;
  if (j.contains("bounds")) {
    const json& b = j["bounds"];
    if (!b.is_object()) c.fail(path + "/bounds", "expected {\"min\": [x,y,z], \"max\": [x,y,z]} in metres");
    c.checkKeys(b, path + "/bounds", {"min", "max"});
    if (!b.contains("min") || !b.contains("max")) c.fail(path + "/bounds", "expected both \"min\" and \"max\"");
    const float u = float(scene.units_to_metres);  // bounds are in the scene's units
    box.lo = c.vec3(b["min"], path + "/bounds/min") * u;
    box.hi = c.vec3(b["max"], path + "/bounds/max") * u;
    if (!(box.lo.x < box.hi.x && box.lo.y < box.hi.y && box.lo.z < box.hi.z))
      c.fail(path + "/bounds", "min must be below max on every axis");
  }

  // Quantity of grids.
  DensityQuantity q = j.contains("soot_density") ? DensityQuantity::SootDensity : DensityQuantity::Extinction;
  if (j.contains("quantity")) {
    const std::string s = c.string(j["quantity"], path + "/quantity");
    if (s == "extinction") q = DensityQuantity::Extinction;
    else if (s == "soot_density") q = DensityQuantity::SootDensity;
    else c.fail(path + "/quantity", "expected \"extinction\" (1/m) or \"soot_density\" (kg/m^3)");
    if (!j.contains("keyframes")) c.fail(path + "/quantity", "only with \"keyframes\" (otherwise the key says it)");
  }
  const std::string qkey = q == DensityQuantity::SootDensity ? "soot_density" : "extinction";
  const float mass_ext = j.contains("mass_extinction") ? float(c.nonNegative(j["mass_extinction"], path + "/mass_extinction")) : 8700.0f;

  std::shared_ptr<Medium> m;
  const json* src = j.contains("keyframes") ? nullptr : &j[qkey];
  if (src && src->is_number()) {
    const float v = float(c.nonNegative(*src, path + "/" + qkey));
    const float sigma = q == DensityQuantity::SootDensity ? v * mass_ext : v;
    if (!(double(sigma) <= Medium::kMaxExtinction))
      c.fail(path + "/" + qkey, "extinction beyond 1e4 1/m (an optical depth of 10 per millimetre)");
    if (j.contains("mesh")) {
      m = Medium::homogeneousMesh(name, objectTriangles(c, scene, c.string(j["mesh"], path + "/mesh"), path + "/mesh"), sigma);
    } else {
      if (box.empty()) c.fail(path + "/bounds", "a homogeneous medium needs \"bounds\" or \"mesh\"");
      m = Medium::homogeneousBox(name, box, sigma);
    }
  } else {
    if (j.contains("mesh")) c.fail(path + "/mesh", "grid media are bounded by their grid (and \"bounds\"); \"mesh\" is for homogeneous media");
    m = Medium::heterogeneous(name, q, box);
    m->setMassExtinction(mass_ext);
    if (src) {
      m->addKeyframe(gridRef(c, *src, path + "/" + qkey, qkey, 0.0f));
    } else {
      const json& ks = j["keyframes"];
      if (!ks.is_array() || ks.empty()) c.fail(path + "/keyframes", "expected a non-empty array of {\"time\": s, \"vdb\": file, \"grid\": name}");
      std::set<double> times;
      for (size_t i = 0; i < ks.size(); ++i) {
        const std::string kp = path + "/keyframes/" + std::to_string(i);
        if (!ks[i].is_object() || !ks[i].contains("time")) c.fail(kp, "expected {\"time\": s, \"vdb\": file, \"grid\": name}");
        const double t = c.number(ks[i]["time"], kp + "/time");
        if (!times.insert(t).second) c.fail(kp + "/time", "two keyframes at the same time");
        m->addKeyframe(gridRef(c, ks[i], kp, qkey, float(t)));
      }
    }
  }
  if (q == DensityQuantity::SootDensity) m->setMassExtinction(mass_ext);

  if (j.contains("spectral_exponent") || j.contains("reference_wavelength")) {
    const float alpha = j.contains("spectral_exponent") ? float(c.number(j["spectral_exponent"], path + "/spectral_exponent")) : 0.0f;
    const float ref = j.contains("reference_wavelength") ? float(c.number(j["reference_wavelength"], path + "/reference_wavelength")) : 633.0f;
    if (!(ref > 100 && ref < 2000)) c.fail(path + "/reference_wavelength", "expected a wavelength in nm");
    if (std::abs(alpha) > 10) c.fail(path + "/spectral_exponent", "expected |alpha| <= 10 (soot: about 1)");
    m->setSpectralExponent(alpha, ref);
  }
  if (j.contains("albedo")) {
    const Spectrum a = c.spectrum(j["albedo"], path + "/albedo");
    for (int b = 0; b < kSpectrumBands; ++b)
      if (!(a[b] >= 0 && a[b] <= 1)) c.fail(path + "/albedo", "single-scattering albedo must be in [0, 1] in every band");
    m->setAlbedo(a);
  }
  if (j.contains("g")) {
    const double g = c.number(j["g"], path + "/g");
    if (!(g > -1 && g < 1)) c.fail(path + "/g", "Henyey-Greenstein g must be in (-1, 1)");
    m->setHenyeyGreensteinG(float(g));
  }
  if (j.contains("emission")) {
    const json& e = j["emission"];
    const std::string ep = path + "/emission";
    if (e.is_object() && e.contains("temperature")) {
      c.checkKeys(e, ep, {"temperature"});
      const json& t = e["temperature"];
      if (t.is_number()) {
        const double kelvin = c.nonNegative(t, ep + "/temperature");
        if (kelvin > 1e5) {
          char got[32];
          std::snprintf(got, sizeof got, "%g", kelvin);
          c.fail(ep + "/temperature", std::string("emission temperature must be at most 1e5 K, got ") + got);
        }
        m->setEmissionTemperature(float(kelvin));
      } else {
        m->setEmissionTemperatureGrid(gridRef(c, t, ep + "/temperature", "temperature", 0.0f));
      }
    } else {
      const Spectrum s = c.spectrum(e, ep);
      for (int b = 0; b < kSpectrumBands; ++b)
        if (!(s[b] >= 0)) c.fail(ep, "emission radiance must be >= 0");
      if (!(photometric(s) <= 1e12)) c.fail(ep, "emission radiance beyond 1e12 cd/m2 (the sun's disc is 1.6e9)");
      m->setEmission(s);
    }
  }
  if (j.contains("majorant_super_voxel")) {
    const json& v = j["majorant_super_voxel"];
    if (!v.is_number_integer() || v.get<int>() < 0) c.fail(path + "/majorant_super_voxel", "expected an integer >= 0 (0: one global majorant)");
    m->setMajorantSuperVoxel(v.get<int>());
  }
  // World bounds check: a medium that misses the whole scene is almost surely a units/transform error.
  const Bounds3 sb = scene.bounds();
  if (!sb.empty()) {
    const Bounds3& mb = m->bounds();
    const Vec3 pad = sb.diagonal() * 0.01f;
    if (mb.empty() || mb.hi.x < sb.lo.x - pad.x || mb.hi.y < sb.lo.y - pad.y || mb.hi.z < sb.lo.z - pad.z ||
        mb.lo.x > sb.hi.x + pad.x || mb.lo.y > sb.hi.y + pad.y || mb.lo.z > sb.hi.z + pad.z)
      c.fail(path, "medium '" + name + "' lies outside the scene's geometry (check the grid transform and units: metres, y up)");
  }
  return m;
}

}  // namespace

void loadMediaSection(const nlohmann::json& media, const std::string& file, const std::string& base_dir, Scene& scene) {
  const Ctx c{file, base_dir};
  if (!media.is_array()) c.fail("/media", "expected an array of media");
  if (media.size() > 8) c.fail("/media", "at most 8 media per scene");
  for (size_t i = 0; i < media.size(); ++i) scene.media.push_back(loadMedium(c, media[i], "/media/" + std::to_string(i), scene));
}

}  // namespace smokevis
