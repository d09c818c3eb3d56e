// `smokevis fds info CASE.smv` and `smokevis fds2vdb CASE.smv --out DIR`: FDS output as smoke
// keyframes (core/fds.h, core/fds_vdb.h; docs/fds-import.md).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include "client/commands.h"
#include "client/fds_convert.h"
#include "core/error.h"
#include "core/fds.h"
#include "core/fds_smoke3d.h"
#include "core/fds_vdb.h"

namespace smokevis::client {
namespace {

using namespace smokevis::fds;

void printInfo(const std::string& smv, bool stats) {
  const FdsCase fc(smv);
  const SmvCase& c = fc.smv();
  std::printf("case      %s (CHID %s)\n", c.file.c_str(), c.chid.c_str());
  if (!c.title.empty()) std::printf("title     %s\n", c.title.c_str());
  std::printf("version   %s\n", c.fds_version.c_str());
  std::printf("times     %.2f .. %.2f s\n", c.t_begin, c.t_end);
  std::printf("meshes    %zu\n", c.meshes.size());
  for (size_t m = 0; m < c.meshes.size(); ++m) {
    const MeshInfo& mi = c.meshes[m];
    double dmin = 1e30, dmax = 0;
    for (const auto* v : {&mi.x, &mi.y, &mi.z})
      for (size_t i = 1; i < v->size(); ++i) {
        dmin = std::min(dmin, (*v)[i] - (*v)[i - 1]);
        dmax = std::max(dmax, (*v)[i] - (*v)[i - 1]);
      }
    std::printf("  %zu %-12s IJK %d x %d x %d  x %.3f..%.3f  y %.3f..%.3f  z %.3f..%.3f m  cells %.4g..%.4g m\n", m + 1,
                mi.id.c_str(), mi.ibar, mi.jbar, mi.kbar, mi.lo.x, mi.hi.x, mi.lo.y, mi.hi.y, mi.lo.z, mi.hi.z, dmin, dmax);
  }
  size_t missing = 0;
  for (const auto& e : c.plot3d) missing += !e.exists;
  std::printf("PLOT3D    %zu dumps with every mesh present (%zu files listed, %zu missing)\n",
              fc.times(Source::Plot3d).size(), c.plot3d.size(), missing);
  if (!c.plot3d.empty()) {
    std::printf("  quantities:");
    for (const auto& q : c.plot3d[0].quantities) std::printf("  %s [%s]", q.label.c_str(), q.units.c_str());
    std::printf("\n");
  }
  for (size_t d = 0; d < fc.times(Source::Plot3d).size(); ++d) {
    std::printf("  t = %8.2f s", fc.times(Source::Plot3d)[d]);
    if (stats) std::printf("  max K = %.4g 1/m", fc.extinction(Source::Plot3d, d).maxValue());
    std::printf("\n");
  }
  std::printf("SMOKE3D   %zu files\n", c.smoke3d.size());
  for (const auto& s : c.smoke3d) {
    std::printf("  mesh %d  %-14s Km %8.1f m2/kg  %s  %s", s.mesh + 1, s.quantity.label.c_str(), s.mass_extinction,
                s.exists ? "" : "(missing)", s.file.c_str());
    if (s.exists) {
      const Smoke3dFile f(s.file);
      if (!f.frames().empty())
        std::printf("  %zu frames, t = %.2f .. %.2f s", f.frames().size(), f.frames().front().time,
                    f.frames().back().time);
    }
    std::printf("\n");
  }
  std::printf("soot SMOKE3D frames with every mesh present: %zu\n", fc.times(Source::Smoke3d).size());
}

struct Fds2VdbOptions : FdsConvertOptions {
  std::string out;
};

void fds2vdb(const Fds2VdbOptions& o) {
  const auto written = convertFdsCase(o, o.out);
  for (const auto& w : written)
    std::printf("t = %8.2f s  %-40s %8zu voxels  max K %.4g 1/m\n", w.time, w.file.c_str(), w.active_voxels,
                w.max_extinction);
  std::printf("wrote %zu keyframes and %s/keyframes.json (source %s, transform %s)\n", written.size(), o.out.c_str(),
              o.source.c_str(), o.transform.c_str());
}

}  // namespace

void addFdsConvertOptions(CLI::App* cmd, FdsConvertOptions& o) {
  cmd->add_option("--source", o.source, "plot3d (default; quantitative) or smoke3d (every frame, 8-bit)")
      ->check(CLI::IsMember({"plot3d", "smoke3d"}));
  cmd->add_option("--transform", o.transform,
                  "Placement of FDS coordinates in the scene, steps separated by ';': identity (default), "
                  "translate:x,y,z, rotate_x|y|z:deg, z_up_to_y_up, matrix:12 numbers (row-major 3x4)");
  cmd->add_option("--voxel", o.voxel, "Voxel size in m (default: the finest FDS cell)");
  cmd->add_option("--times", o.times, "Only the dumps nearest these times (s)")->delimiter(',');
  cmd->add_flag("--raw-walls", o.raw_walls, "SMOKE3D: keep the ghost-cell-halved values on solid walls");
}

std::vector<fds::WrittenKeyframe> convertFdsCase(const FdsConvertOptions& o, const std::string& out_dir) {
  using namespace smokevis::fds;
  const Source src = parseSource(o.source);
  const Placement pl = Placement::parse(o.transform);
  const FdsCase fc(o.smv, Smoke3dOptions{!o.raw_walls});
  if (!fc.has(src))
    throw InputError(o.smv, sourceName(src), std::string("the case has no ") + sourceName(src) +
                                                 " dumps with every mesh present (see `smokevis fds info`)");
  std::vector<size_t> dumps;
  for (double t : o.times) {  // nearest dump to each requested time
    const auto& ts = fc.times(src);
    size_t best = 0;
    for (size_t i = 1; i < ts.size(); ++i)
      if (std::abs(ts[i] - t) < std::abs(ts[best] - t)) best = i;
    if (dumps.empty() || dumps.back() != best) dumps.push_back(best);
  }
  VdbOptions vo;
  if (o.voxel != 0 && !(o.voxel >= 1e-3 && o.voxel <= 100))
    throw UsageError("--voxel: expected a voxel size in [0.001, 100] m (or none: the finest FDS cell), got " +
                     std::to_string(o.voxel));
  vo.voxel_size = o.voxel;
  return writeVdbKeyframes(fc, src, pl, out_dir, vo, dumps);
}

namespace {

const CommandRegistration reg(300, [](CLI::App& app) {
  auto* fds = app.add_subcommand("fds", "Inspect FDS (Fire Dynamics Simulator) output");
  fds->require_subcommand(1);
  auto* info = fds->add_subcommand("info", "Print the meshes, dump times and quantities of an FDS case");
  auto info_smv = std::make_shared<std::string>();
  auto info_stats = std::make_shared<bool>(false);
  info->add_option("case", *info_smv, "CASE.smv")->required();
  info->add_flag("--stats", *info_stats, "Also read every PLOT3D dump and print its maximum extinction");
  info->callback([info_smv, info_stats] { printInfo(*info_smv, *info_stats); });

  auto o = std::make_shared<Fds2VdbOptions>();
  auto* cmd = app.add_subcommand("fds2vdb", "Convert FDS soot to OpenVDB smoke keyframes (extinction, 1/m)");
  cmd->add_option("case", o->smv, "CASE.smv")->required();
  cmd->add_option("--out", o->out, "Output directory (one .vdb per dump + keyframes.json)")->required();
  addFdsConvertOptions(cmd, *o);
  cmd->callback([o] { fds2vdb(*o); });
});

}  // namespace
}  // namespace smokevis::client
