// `smokevis report DIR`: builds the self-contained HTML visibility report (study/report.h) from a
// study output folder (rows.json or rows.csv, and the frames they name), so in-process studies and
// the daemon's results share one report.
#include <iostream>
#include <memory>

#include "client/commands.h"
#include "study/report.h"

namespace smokevis::client {
namespace {

struct ReportOptions {
  std::string dir, out, title;
  int max_frames = 8, max_rows = 2000, max_points = 4;
};

const CommandRegistration reg(300, [](CLI::App& app) {
  auto opt = std::make_shared<ReportOptions>();
  auto* cmd = app.add_subcommand("report", "Build the HTML visibility report from a study output folder");
  cmd->add_option("dir", opt->dir, "study output folder (rows.json or rows.csv, frames)")->required();
  cmd->add_option("--out,-o", opt->out, "report file (default DIR/report.html)");
  cmd->add_option("--title", opt->title, "report title (default from the study name)");
  cmd->add_option("--max-frames", opt->max_frames, "key frames shown")->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-rows", opt->max_rows, "rows listed in the table")->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-points", opt->max_points, "route points drawn per plot")->check(CLI::PositiveNumber);
  cmd->callback([opt] {
    ReportInput in = reportInputFromFolder(opt->dir);
    if (!opt->title.empty()) in.title = opt->title;
    in.max_key_frames = opt->max_frames;
    in.max_table_rows = opt->max_rows;
    in.max_plot_points = opt->max_points;
    const std::string out = opt->out.empty() ? opt->dir + "/report.html" : opt->out;
    writeHtmlReport(in, out);
    std::cout << "report: " << out << " (" << in.rows.size() << " rows)\n";
    for (const std::string& s : plainLanguageSummary(in.rows)) std::cout << "  " << s << "\n";
  });
});

}  // namespace
}  // namespace smokevis::client
