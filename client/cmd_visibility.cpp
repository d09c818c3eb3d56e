// `smokevis visibility-classic CASE.smv --signs SIGNS.json --out DIR`: Jin / FDSVisMap classic
// visibility of exit signs along routes, from FDS smoke (study/visibility_classic.h).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "client/commands.h"
#include "core/error.h"
#include "core/fds.h"
#include "study/visibility_classic.h"

namespace smokevis::client {
namespace {

struct Options {
  std::string smv, signs, out, source = "plot3d";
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
  // No scene geometry here: the FDS domain is assumed free of obstructions between observer and
  // sign (the bundled corridor has none). Obstruction masking needs the scene: study runs.
  const auto rows = classicVisibility(sr.signs, sr.routes, times, K, nullptr, sr.params);
  std::filesystem::create_directories(o.out);
  const std::string csv = (std::filesystem::path(o.out) / "classic_rows.csv").string();
  const std::string js = (std::filesystem::path(o.out) / "classic_rows.json").string();
  std::ofstream(csv) << classicRowsCsv(rows);
  nlohmann::json j = classicRowsJson(rows);
  j["fds_case"] = std::filesystem::absolute(o.smv).lexically_normal().string();
  j["source"] = fds::sourceName(src);
  j["v_max"] = sr.params.v_max;
  j["step"] = sr.params.step;
  std::ofstream(js) << j.dump(1) << "\n";
  std::printf("%zu rows (%zu times x %zu signs x route points) -> %s, %s\n", rows.size(), times.size(),
              sr.signs.size(), csv.c_str(), js.c_str());
  for (const auto& [route, t] : classicRouteAset(rows)) {
    if (t)
      std::printf("route %-16s ASET %.2f s (first time a point sees no sign)\n", route.c_str(), *t);
    else
      std::printf("route %-16s every point sees a sign at every time\n", route.c_str());
  }
}

const CommandRegistration reg(310, [](CLI::App& app) {
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("visibility-classic",
                                 "Classic (Jin, FDSVisMap) exit-sign visibility along routes from FDS smoke");
  cmd->add_option("case", o->smv, "CASE.smv")->required();
  cmd->add_option("--signs", o->signs, "Signs and routes JSON (smokevis-signs-routes/1)")->required();
  cmd->add_option("--out", o->out, "Output directory (classic_rows.csv, classic_rows.json)")->required();
  cmd->add_option("--source", o->source, "plot3d (default) or smoke3d (every frame)")
      ->check(CLI::IsMember({"plot3d", "smoke3d"}));
  cmd->add_flag("--raw-walls", o->raw_walls, "SMOKE3D: keep the ghost-cell-halved values on solid walls");
  cmd->callback([o] { run(*o); });
});

}  // namespace
}  // namespace smokevis::client
