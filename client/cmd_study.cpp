// `smokevis study STUDY.json --out DIR [--method M] [--threads N]`: runs a study in-process (the
// embedded default) through study/, the same library the daemon uses. With --server, the
// `study submit` subcommand (client/cmd_remote.cpp) sends it to a daemon instead.
#include <cstdio>
#include <iostream>
#include <optional>

#include <nlohmann/json.hpp>

#include <spdlog/spdlog.h>

#include "cache/render_methods.h"
#include "client/cli_util.h"
#include "client/commands.h"
#include "client/progress_line.h"
#include "core/error.h"
#include "core/geometry.h"
#include "core/scene_loader.h"
#include "study/study.h"
#include "study/study_runner.h"
#include "study/visibility_rows.h"

namespace smokevis::client {
void runStudyRemote(const std::string& study_path, const std::string& out, const std::string& method);  // cmd_remote.cpp
bool remoteRequested();

namespace {

struct StudyArgs {
  std::string study, out, method;
  int threads = 0;
  bool quiet = false;
} args;

// The engineer's answer in two lines per route: when it loses sight of every sign, by each metric.
void printVisibilitySummary(const nlohmann::json& v, const std::string& out) {
  std::cout << "visibility: " << v["rows"].get<size_t>() << " rows (" << v["times"].get<size_t>() << " times, "
            << v["signs"].get<size_t>() << " signs) -> " << out << "/" << v["rows_csv"].get<std::string>() << ", "
            << out << "/" << v["report"].get<std::string>() << "\n";
  for (auto it = v["route_aset_s"].begin(); it != v["route_aset_s"].end(); ++it)
    for (const char* metric : {"classic", "rendered"}) {
      if (!it.value().contains(metric)) continue;
      const auto& t = it.value()[metric];
      // (absent in the stats of daemons from before it)
      const nlohmann::json until =
          v.value(nlohmann::json::json_pointer("/route_aset_seen_until_s/" + it.key() + "/" + metric), nlohmann::json());
      auto number = [](const nlohmann::json& x) {
        return x.is_number() ? std::optional<double>(x.get<double>()) : std::nullopt;
      };
      std::cout << "  route " << it.key() << ", " << metric << ": " << asetLine(number(t), number(until)) << "\n";
    }
}

void runInProcess() {
  if (args.study.empty()) throw UsageError("study: give STUDY.json (or use `study submit` with --server)");
  const Study study = loadStudy(args.study);
  if (args.out.empty()) args.out = "out/" + study.name;
  if (study.scene.path.empty())
    throw InputError(args.study, "/scene", "names a held scene id '" + study.scene.id +
                                               "'; only a daemon holds scenes: use --server HOST:PORT study submit");
  const std::string method = args.method.empty() ? study.method : args.method;
  checkMethod(method, args.study);
  spdlog::set_level(args.quiet ? spdlog::level::warn : spdlog::level::info);
  const Scene scene = loadCheckedScene(study.scene.path);
  const RayTracer tracer(scene);
  auto cache = makeCacheState();
  ProgressLine bar("study " + study.name);
  StudyRunOptions opt;
  opt.out_dir = args.out;
  opt.method = method;
  opt.threads = args.threads;
  opt.progress = [&](const StudyProgress& p) {
    if (!args.quiet)
      bar.update(p.fraction, "frame " + std::to_string(p.frames_done) + "/" + std::to_string(p.frames_total),
                 p.eta_seconds);
    return true;
  };
  const StudyRunResult r = runStudy(study, scene, tracer, cache.get(), opt);
  if (!args.quiet) bar.finish();
  std::cout << "wrote " << r.frames.size() << " frame(s) and study_stats.json to " << args.out << "\n";
  if (r.stats.contains("visibility")) printVisibilitySummary(r.stats["visibility"], args.out);
}

const CommandRegistration reg(300, [](CLI::App& app) {
  auto* cmd = app.add_subcommand("study", "Run a study (camera path over simulation time) in-process");
  cmd->add_option("STUDY", args.study, "study JSON (smokevis-study/1, docs/study-format.md)");
  cmd->add_option("--out", args.out, "output directory for frames and study_stats.json (default out/<study name>)");
  cmd->add_option("--method", args.method, "override the study's method (pt, aric, ...)");
  cmd->add_option("--threads", args.threads, "worker threads (0 = all cores)");
  cmd->add_flag("--quiet", args.quiet, "no progress bar");
  cmd->fallthrough();
  cmd->callback([cmd] {
    if (!cmd->get_subcommands().empty()) return;  // `study submit` (remote) ran instead
    if (remoteRequested()) {  // --server given: the same study on the daemon, waiting for its results
      if (args.study.empty()) throw UsageError("study: give STUDY.json");
      if (args.out.empty()) args.out = "out/" + loadStudy(args.study).name;  // as in-process
      if (args.threads != 0)
        std::cerr << "note: --threads is ignored with --server: the daemon's threads_per_job sets a job's threads\n";
      runStudyRemote(args.study, args.out, args.method);
      return;
    }
    runInProcess();
  });
});

}  // namespace
}  // namespace smokevis::client
