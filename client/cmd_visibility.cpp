// `smokevis visibility-classic CASE.smv --signs SIGNS.json --out DIR [--scene SCENE.json]`: Jin /
// FDSVisMap classic visibility of exit signs along routes, from FDS smoke
// (study/visibility_classic.h). With --scene, sight lines blocked by the scene's geometry are
// obstructions (lineOfSight, the same test as the study runner's visibility study); without it
// obstructions are not checked, and a warning says so.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "client/cli_util.h"
#include "client/commands.h"
#include "core/error.h"
#include "core/fds.h"
#include "core/fds_vdb.h"
#include "core/geometry.h"
#include "core/scene_loader.h"
#include "study/visibility_classic.h"

namespace smokevis::client {
namespace {

struct Options {
  std::string smv, signs, out, scene, source = "plot3d";
  bool raw_walls = false;
};

void run(const Options& o) {
  const fds::Source src = fds::parseSource(o.source);
  const SignsRoutes sr = loadSignsRoutes(o.signs);
  const fds::FdsCase fc(o.smv, fds::Smoke3dOptions{!o.raw_walls});
  if (!fc.has(src)) throw InputError(o.smv, fds::sourceName(src), "the case has no such dumps");
  const fds::ExtinctionSeries series(fc, src);
  // Evaluate at the dump times: each time uses its own field exactly.
  const auto& frames = series.frames();
  std::vector<double> times = series.times();
  ExtinctionFn K = [&frames, &times](const Vec3& p, double t) {
    const size_t i = size_t(std::lower_bound(times.begin(), times.end(), t) - times.begin());
    return frames[std::min(i, frames.size() - 1)].extinctionAt(p);
  };
  // Obstructions: ray casts through the scene's geometry, which must be in FDS coordinates (the
  // signs, routes and K are). Without a scene nothing is checked.
  std::unique_ptr<Scene> scene;
  std::unique_ptr<RayTracer> tracer;
  LineOfSightFn los;
  if (!o.scene.empty()) {
    scene = std::make_unique<Scene>(loadCheckedScene(o.scene));
    tracer = std::make_unique<RayTracer>(*scene);
    los = lineOfSight(*tracer);
  } else {
    std::fprintf(stderr,
                 "warning: visibility-classic without --scene: obstructions are NOT checked; a sign behind a "
                 "wall counts as visible when the smoke is thin (rows: line_of_sight_checked = 0). Give "
                 "--scene SCENE.json (FDS coordinates) to check them.\n");
  }
  const auto rows = classicVisibility(sr.signs, sr.routes, times, K, los, sr.params);
  std::filesystem::create_directories(o.out);
  const std::string csv = (std::filesystem::path(o.out) / "classic_rows.csv").string();
  const std::string js = (std::filesystem::path(o.out) / "classic_rows.json").string();
  std::ofstream(csv) << classicRowsCsv(rows);
  nlohmann::json j = classicRowsJson(rows);
  // Paths relative to the output folder, as fds2vdb records them (caseRelativeTo).
  j["fds_case"] = fds::caseRelativeTo(o.smv, o.out);
  j["scene"] = o.scene.empty() ? nlohmann::json(nullptr) : nlohmann::json(fds::caseRelativeTo(o.scene, o.out));
  j["obstructions_checked"] = !o.scene.empty();
  j["source"] = fds::sourceName(src);
  j["v_max"] = sr.params.v_max;
  j["step"] = sr.params.step;
  std::ofstream(js) << j.dump(1) << "\n";
  std::printf("%zu rows (%zu times x %zu signs x route points) -> %s, %s\n", rows.size(), times.size(),
              sr.signs.size(), csv.c_str(), js.c_str());
  if (!o.scene.empty()) {
    size_t blocked = 0;
    for (const ClassicRow& r : rows) blocked += !r.line_of_sight;
    std::printf("obstructions checked against %s: %zu rows with the line of sight blocked\n", o.scene.c_str(),
                blocked);
  } else {
    std::printf("obstructions NOT checked (no --scene)\n");
  }
  for (const RouteAset& a : classicRouteAset(rows))
    std::printf("route %-16s %s\n", a.route.c_str(), asetLine(a.aset_s, a.seen_until_s).c_str());
}

const CommandRegistration reg(310, [](CLI::App& app) {
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("visibility-classic",
                                 "Classic (Jin, FDSVisMap) exit-sign visibility along routes from FDS smoke");
  cmd->add_option("case", o->smv, "CASE.smv")->required();
  cmd->add_option("--signs", o->signs, "Signs and routes JSON (smokevis-signs-routes/1)")->required();
  cmd->add_option("--out", o->out, "Output directory (classic_rows.csv, classic_rows.json)")->required();
  cmd->add_option("--scene", o->scene,
                  "Scene JSON in FDS coordinates: sight lines blocked by its geometry are obstructions "
                  "(without it obstructions are not checked)");
  cmd->add_option("--source", o->source, "plot3d (default) or smoke3d (every frame)")
      ->check(CLI::IsMember({"plot3d", "smoke3d"}));
  cmd->add_flag("--raw-walls", o->raw_walls, "SMOKE3D: keep the ghost-cell-halved values on solid walls");
  cmd->callback([o] { run(*o); });
});

}  // namespace
}  // namespace smokevis::client
