// `smokevis scene-info SCENE.json [--json]`: validate a scene and summarise it in photometric
// terms (what the loader made of every light: luminance, intensity, flux, illuminance).
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <iostream>

#include <nlohmann/json.hpp>

#include "client/cli_util.h"
#include "client/commands.h"
#include "core/scene_loader.h"

namespace smokevis::client {
namespace {

constexpr double kPiD = 3.14159265358979323846;

const char* kindName(LightKind k) {
  switch (k) {
    case LightKind::Point: return "point";
    case LightKind::Spot: return "spot";
    case LightKind::Directional: return "directional";
    case LightKind::Area: return "area";
  }
  return "?";
}

double r6(double x) {  // 6 significant digits, for readable output
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", x);
  return std::stod(b);
}
nlohmann::json vec(const Vec3& v) { return {r6(v.x), r6(v.y), r6(v.z)}; }

nlohmann::json summarise(const Scene& s) {
  nlohmann::json j;
  j["file"] = s.file;
  j["name"] = s.name;
  j["triangles"] = s.mesh.triangles.size();
  j["objects"] = s.object_names.size();
  const Bounds3 b = s.bounds();
  if (!b.empty()) j["bounds_m"] = {vec(b.lo), vec(b.hi)};
  const double yd65 = photometric(illuminantD65());
  for (const Material& m : s.materials)
    j["materials"].push_back({{"name", m.name},
                              {"luminous_reflectance_d65", photometric(m.reflectance * illuminantD65()) / yd65},
                              {"min", m.reflectance.minValue()},
                              {"max", m.reflectance.maxValue()}});
  for (const Light& l : s.lights) {
    nlohmann::json e = {{"name", l.name}, {"kind", kindName(l.kind)}};
    switch (l.kind) {
      case LightKind::Area: {
        const double lv = photometric(l.spectrum);
        e["luminance_cd_m2"] = r6(lv);
        e["area_m2"] = r6(l.area);
        e["triangles"] = l.tri_count;
        e["two_sided"] = l.two_sided;
        e["flux_lm"] = r6(lv * kPiD * l.area * (l.two_sided ? 2 : 1));
        break;
      }
      case LightKind::Point:
        e["position_m"] = vec(l.position);
        e["intensity_cd"] = l.intensity_cd;
        e["flux_lm"] = 4 * kPiD * l.intensity_cd;
        break;
      case LightKind::Spot:
        e["position_m"] = vec(l.position);
        e["axis"] = vec(-l.frame.z);
        if (l.ies) {
          e["ies"] = l.ies->file;
          e["max_intensity_cd"] = l.ies->maxCandela();
          e["ies_flux_lm"] = l.ies->total_lumens;
        } else {
          e["intensity_cd"] = l.intensity_cd;
        }
        if (l.cos_outer > -1) {
          e["cone_inner_deg"] = std::acos(double(l.cos_inner)) * 180 / kPiD;
          e["cone_outer_deg"] = std::acos(double(l.cos_outer)) * 180 / kPiD;
        }
        break;
      case LightKind::Directional:
        e["direction"] = vec(l.direction);
        e["illuminance_lx"] = photometric(l.spectrum);
        break;
    }
    j["lights"].push_back(e);
  }
  const Camera& c = s.camera;
  j["camera"] = {{"position_m", vec(c.position)}, {"look_at_m", vec(c.look_at)}, {"up", vec(c.up)},
                 {"vfov_deg", r6(c.vfov_degrees)}, {"width", c.width}, {"height", c.height}};
  j["media"] = s.media.size();
  return j;
}

void printText(const nlohmann::json& j) {
  std::cout << "scene " << j["name"].get<std::string>() << " (" << j["file"].get<std::string>() << ")\n"
            << "  " << j["triangles"] << " triangles, " << j["objects"] << " objects, " << j["media"] << " media\n";
  if (j.contains("bounds_m")) std::cout << "  bounds (m): " << j["bounds_m"][0].dump() << " .. " << j["bounds_m"][1].dump() << "\n";
  std::cout << std::setprecision(6);
  if (j.contains("materials"))
    for (const auto& m : j["materials"])
      std::cout << "  material " << m["name"].get<std::string>() << ": luminous reflectance (D65) "
                << m["luminous_reflectance_d65"].get<double>() << ", bands " << m["min"].get<double>() << ".."
                << m["max"].get<double>() << "\n";
  if (j.contains("lights"))
    for (const auto& l : j["lights"]) {
      std::cout << "  light " << l["name"].get<std::string>() << " [" << l["kind"].get<std::string>() << "]";
      for (auto it = l.begin(); it != l.end(); ++it)
        if (it.key() != "name" && it.key() != "kind") std::cout << " " << it.key() << "=" << it.value().dump();
      std::cout << "\n";
    }
  std::cout << "  camera " << j["camera"].dump() << "\n";
}

const CommandRegistration reg(50, [](CLI::App& app) {
  auto* cmd = app.add_subcommand("scene-info", "Validate a scene JSON and print what was loaded (photometric summary)");
  auto file = std::make_shared<std::string>();
  auto as_json = std::make_shared<bool>(false);
  cmd->add_option("scene", *file, "scene file (smokevis-scene/1, see docs/scene-format.md)")->required();
  cmd->add_flag("--json", *as_json, "print the summary as JSON");
  cmd->callback([file, as_json] {
    const Scene s = loadCheckedScene(*file);
    const nlohmann::json j = summarise(s);
    if (*as_json) std::cout << j.dump(2) << "\n";
    else printText(j);
  });
});

}  // namespace
}  // namespace smokevis::client
