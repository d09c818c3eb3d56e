// `smokevis illuminance`: illuminance (lux) and its standard error at sensor points, the
// calculation grid of lighting engineers. Sensors: CSV rows x,y,z,nx,ny,nz in scene units.
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cache/render_methods.h"
#include "client/cli_util.h"
#include "client/commands.h"
#include "core/error.h"
#include "core/geometry.h"
#include "core/scene_loader.h"

namespace smokevis::client {

// Parses sensor rows "x,y,z,nx,ny,nz" ('#' comments, blank lines and one non-numeric header line
// allowed); positions are multiplied by `to_metres` (scene units -> m). Throws InputError naming
// the file and the line.
std::vector<Sensor> readSensorsCsv(const std::string& path, double to_metres, std::vector<std::string>* rows) {
  std::ifstream f(path);
  if (!f) throw InputError(path, "", "cannot open the sensor file (expected CSV rows x,y,z,nx,ny,nz)");
  std::vector<Sensor> out;
  std::string line;
  int lineno = 0;
  bool header_seen = false;
  while (std::getline(f, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    std::vector<double> v;
    std::stringstream ss(line);
    std::string cell;
    bool numeric = true;
    while (std::getline(ss, cell, ',')) {
      try {
        size_t used = 0;
        const double x = std::stod(cell, &used);
        if (cell.find_first_not_of(" \t", used) != std::string::npos) numeric = false;
        v.push_back(x);
      } catch (const std::exception&) {
        numeric = false;
      }
    }
    const std::string where = "line " + std::to_string(lineno);
    if (!numeric) {
      if (out.empty() && !header_seen) {  // one header line before the data
        header_seen = true;
        continue;
      }
      throw InputError(path, where, "expected 6 numbers x,y,z,nx,ny,nz, got '" + line + "'");
    }
    if (v.size() != 6) throw InputError(path, where, "expected 6 numbers x,y,z,nx,ny,nz, got " + std::to_string(v.size()));
    for (double x : v)
      if (!std::isfinite(x)) throw InputError(path, where, "non-finite number; sensors need finite coordinates");
    const Vec3 n{float(v[3]), float(v[4]), float(v[5])};
    if (!(lengthSquared(n) > 0)) throw InputError(path, where, "normal (nx,ny,nz) is zero; give the direction the sensor faces");
    if (rows) rows->push_back(line);
    out.push_back({Vec3{float(v[0] * to_metres), float(v[1] * to_metres), float(v[2] * to_metres)}, normalize(n)});
  }
  if (out.empty()) throw InputError(path, "", "no sensors (expected CSV rows x,y,z,nx,ny,nz)");
  return out;
}

namespace {
struct IlluminanceOptions {
  std::string scene, sensors, out, method = "pt", stats;
  int samples = 1024, threads = 0;
  uint64_t seed = 0;
  double time = 0;
  CacheParams cache;
};

void runIlluminance(const IlluminanceOptions& o) {
  requireWritableOutput(o.out, "--out");
  requireWritableOutput(o.stats, "--stats");
  Scene scene = loadCheckedScene(o.scene);
  const double unit = scene.units_to_metres;
  std::vector<std::string> rows;
  const std::vector<Sensor> sensors = readSensorsCsv(o.sensors, unit, &rows);
  const RayTracer tracer(scene);
  RenderSettings rs;
  rs.seed = o.seed;
  rs.threads = o.threads;
  rs.time = float(o.time);
  auto state = makeCacheState();
  nlohmann::json st;
  const auto res = irradianceWithMethod(o.method, scene, tracer, sensors, o.samples, rs, o.cache, state.get(), &st);
  std::ofstream f(o.out);
  if (!f) throw UsageError("--out " + o.out + ": cannot write");
  f << "x,y,z,nx,ny,nz,lux,lux_stderr,samples_nonzero\n" << std::setprecision(9);
  std::vector<size_t> unreached;  // sensors no sample carried light to
  for (size_t i = 0; i < sensors.size(); ++i) {  // the input row as given, then the results
    std::string row = rows[i];
    row.erase(row.find_last_not_of(" \t") + 1);
    f << row << ',' << res[i].lux << ',' << res[i].lux_stderr << ',';
    if (res[i].samples_nonzero >= 0) f << res[i].samples_nonzero;  // empty: the method does not count them
    f << '\n';
    if (res[i].samples_nonzero == 0) unreached.push_back(i);
  }
  if (!unreached.empty()) {
    std::string which;
    for (size_t k = 0; k < unreached.size() && k < 8; ++k) which += (k ? ", " : "") + std::to_string(unreached[k] + 1);
    if (unreached.size() > 8) which += ", ...";
    std::cerr << "warning: " << unreached.size() << " of " << sensors.size() << " sensors (number " << which
              << " in " << o.sensors << ") got no light in any of their " << o.samples
              << " samples: their 0 +- 0 lux is below what that many samples resolve (e.g. behind dense smoke), "
                 "not a measured darkness; raise --samples to resolve it\n";
  }
  if (!o.stats.empty()) {
    std::ofstream sf(o.stats);
    sf << st.dump(2) << "\n";
  }
  std::cout << "wrote " << o.out << " (" << sensors.size() << " sensors, " << o.samples << " samples each, " << o.method
            << ")\n";
}

const CommandRegistration reg(20, [](CLI::App& app) {
  auto o = std::make_shared<IlluminanceOptions>();
  auto* cmd = app.add_subcommand("illuminance", "Illuminance (lux) and its standard error at sensor points");
  cmd->add_option("scene", o->scene, "Scene JSON (smokevis-scene/1)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--sensors", o->sensors, "CSV rows x,y,z,nx,ny,nz in scene units")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out, "Output CSV: the sensor columns plus lux, lux_stderr, samples_nonzero")->required();
  cmd->add_option("--samples", o->samples, "Irradiance samples per sensor")->capture_default_str()->check(CLI::Range(1, 1 << 26));
  cmd->add_option("--method", o->method, "pt (path traced) or a cache")->capture_default_str();
  cmd->add_option("--seed", o->seed, "Random seed")->capture_default_str();
  cmd->add_option("--threads", o->threads, "Worker threads (0 = all cores)")->capture_default_str()->check(CLI::Range(0, 4096));
  cmd->add_option("--time", o->time, "Simulation time in s")->capture_default_str()->check(CLI::Range(0.0, 1e9));
  cmd->add_option("--stats", o->stats, "Write run statistics as JSON");
  cmd->callback([o] { runIlluminance(*o); });
});
}  // namespace
}  // namespace smokevis::client
