// `smokevis smoke-keyframes`: writes procedural smoke-layer keyframes (core/smoke_layer.h) as .vdb
// files and prints the scene JSON "keyframes" entries for them.
#include <iostream>
#include <sstream>

#include "client/commands.h"
#include "core/smoke_layer.h"

namespace smokevis::client {
namespace {

std::vector<float> parseList(const std::string& s, const std::string& what) {
  std::vector<float> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      v.push_back(std::stof(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw UsageError(what + ": expected comma-separated numbers, got '" + s + "'");
    }
  }
  return v;
}

const CommandRegistration reg(300, [](CLI::App& app) {
  auto* cmd = app.add_subcommand("smoke-keyframes", "Write procedural smoke-layer keyframes (.vdb) for a corridor");
  struct Opts {
    std::string out, times = "0,60,120", depths = "0.4,0.9,1.4", size = "2,2.5,20", origin = "0,0,0", axis = "z";
    float voxel = 0.125f, extinction = 0.5f, interface_thickness = 0.08f, gradient = 0.4f, ripple = 0.1f;
    bool soot = false;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("--out", o->out, "output directory")->required();
  cmd->add_option("--times", o->times, "keyframe times in s, comma-separated")->capture_default_str();
  cmd->add_option("--depths", o->depths, "smoke layer depth below the ceiling (m) at each time")->capture_default_str();
  cmd->add_option("--size", o->size, "corridor extent x,y,z in m (y up)")->capture_default_str();
  cmd->add_option("--origin", o->origin, "corridor minimum corner x,y,z in m")->capture_default_str();
  cmd->add_option("--axis", o->axis, "corridor length axis: x or z")->capture_default_str();
  cmd->add_option("--voxel", o->voxel, "voxel edge in m")->capture_default_str();
  cmd->add_option("--extinction", o->extinction, "extinction in the layer, 1/m (at the reference wavelength)")->capture_default_str();
  cmd->add_option("--interface", o->interface_thickness, "interface thickness in m")->capture_default_str();
  cmd->add_option("--gradient", o->gradient, "relative density drop along the corridor")->capture_default_str();
  cmd->add_option("--ripple", o->ripple, "relative amplitude of a smooth spatial ripple")->capture_default_str();
  cmd->add_flag("--soot-density", o->soot, "write grid \"soot_density\" (kg/m^3, extinction / 8700) instead of \"extinction\"");
  cmd->callback([o] {
    SmokeLayerParams p;
    const std::vector<float> size = parseList(o->size, "--size"), origin = parseList(o->origin, "--origin");
    if (size.size() != 3 || origin.size() != 3) throw UsageError("--size and --origin take x,y,z");
    p.corridor_min = Vec3(origin[0], origin[1], origin[2]);
    p.corridor_max = p.corridor_min + Vec3(size[0], size[1], size[2]);
    if (o->axis != "x" && o->axis != "z") throw UsageError("--axis: expected x or z");
    p.length_axis = o->axis == "x" ? 0 : 2;
    p.voxel = o->voxel;
    p.sigma_layer = o->extinction;
    p.interface_thickness = o->interface_thickness;
    p.gradient = o->gradient;
    p.ripple = o->ripple;
    p.soot_density = o->soot;
    const auto files = writeSmokeKeyframes(p, parseList(o->times, "--times"), parseList(o->depths, "--depths"), o->out);
    std::cout << "\"keyframes\": [\n";
    for (size_t i = 0; i < files.size(); ++i)
      std::cout << "  {\"time\": " << files[i].time << ", \"vdb\": \"" << files[i].path << "\", \"grid\": \""
                << (p.soot_density ? "soot_density" : "extinction") << "\"}" << (i + 1 < files.size() ? "," : "")
                << "\n";
    std::cout << "]\n";
  });
});

}  // namespace
}  // namespace smokevis::client
