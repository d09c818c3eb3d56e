#include "study/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/input_file.h"

namespace smokevis {

namespace fs = std::filesystem;

namespace {

// Okabe & Ito colour-blind-safe palette.
const char* kPalette[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442"};

std::string fmt(double v, int digits = 3) {
  if (!std::isfinite(v)) return "–";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string fmtTime(double t) { return fmt(t, 6) + " s"; }

// The rendered verdict of a row as shown; rows files written before the decision existed (no
// rendered_decision) fall back to the flag.
std::string renderedVerdict(const VisibilityRow& r) {
  if (r.rendered_decision.empty()) return r.rendered_visible ? "visible" : "lost";
  if (r.rendered_decision == "not_visible") return "not visible";
  if (r.rendered_decision == "no_signal") return "no signal";
  return r.rendered_decision;
}

// "C = 0.123 ± 0.004" (the ± only when the row has a standard error).
std::string contrastText(const VisibilityRow& r) {
  return "C = " + fmt(r.contrast, 3) + (r.contrast_stderr > 0 ? " ± " + fmt(r.contrast_stderr, 2) : "");
}

// Why a rendered row is not visible, for the summary.
std::string renderedLossReason(const VisibilityRow& r) {
  if (!r.rendered_valid) return " (" + r.reason + ")";
  if (r.rendered_decision == "no_signal")
    return " (no signal: sign and surround both render dark; counted as not visible)";
  if (r.rendered_decision == "indeterminate") {
    if (r.reason.find("mostly dark") != std::string::npos)
      return " (rendered contrast undetermined: " + r.reason.substr(r.reason.find(':') + 2) +
             "; counted as not visible)";
    return " (rendered contrast " + contrastText(r) + " cannot be told from the threshold " + fmt(r.threshold, 2) +
           " at " + fmt(r.decision_z, 2) + " standard errors; counted as not visible)";
  }
  return " (rendered contrast " + fmt(std::fabs(r.contrast), 2) +
         (r.contrast_stderr > 0 ? " ± " + fmt(r.contrast_stderr, 2) : "") + " below the threshold " +
         fmt(r.threshold, 2) + ")";
}

std::string readBinary(const std::string& path, bool* ok) {
  // Only regular files (a frame path in a rows file naming /dev/zero would never end).
  std::error_code ec;
  *ok = std::filesystem::is_regular_file(path, ec);
  if (!*ok) return {};
  std::ifstream in(path, std::ios::binary);
  *ok = bool(in);
  if (!in) return {};
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string resolve(const std::string& base, const std::string& rel) {
  if (rel.empty() || base.empty() || fs::path(rel).is_absolute()) return rel;
  return (fs::path(base) / rel).string();
}

// "Nice" linear ticks (Heckbert 1990, "Nice numbers for graph labels").
double niceNumber(double x, bool round) {
  const double e = std::floor(std::log10(x));
  const double f = x / std::pow(10.0, e);
  double nf;
  if (round) nf = f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10;
  else nf = f <= 1 ? 1 : f <= 2 ? 2 : f <= 5 ? 5 : 10;
  return nf * std::pow(10.0, e);
}

std::vector<double> niceTicks(double lo, double hi, double* nlo, double* nhi) {
  if (!(hi > lo)) {
    const double pad = std::max(1.0, std::fabs(lo) * 0.1);
    lo -= pad;
    hi += pad;
  }
  const double range = niceNumber(hi - lo, false);
  const double step = niceNumber(range / 5, true);
  *nlo = std::floor(lo / step) * step;
  *nhi = std::ceil(hi / step) * step;
  std::vector<double> t;
  for (double v = *nlo; v <= *nhi + 0.5 * step; v += step) t.push_back(std::fabs(v) < 1e-12 * step ? 0.0 : v);
  return t;
}

struct PointKey {
  std::string route;
  int point;
  bool operator<(const PointKey& o) const { return std::tie(route, point) < std::tie(o.route, o.point); }
};

std::vector<std::string> signsInOrder(const std::vector<VisibilityRow>& rows) {
  std::vector<std::string> s;
  std::set<std::string> seen;
  for (const auto& r : rows)
    if (seen.insert(r.sign).second) s.push_back(r.sign);
  return s;
}

// Up to n route points spread evenly over the sorted list.
std::vector<PointKey> pickPoints(const std::vector<VisibilityRow>& rows, const std::string& sign, int n) {
  std::set<PointKey> all;
  for (const auto& r : rows)
    if (r.sign == sign) all.insert({r.route, r.point});
  std::vector<PointKey> v(all.begin(), all.end());
  if (int(v.size()) <= n || n <= 0) return v;
  std::vector<PointKey> out;
  for (int i = 0; i < n; ++i) out.push_back(v[size_t(std::lround(double(i) * (v.size() - 1) / (n - 1)))]);
  out.erase(std::unique(out.begin(), out.end(), [](const PointKey& a, const PointKey& b) {
              return !(a < b) && !(b < a);
            }),
            out.end());
  return out;
}

std::string pointName(const PointKey& k, bool several_routes) {
  return (several_routes ? k.route + " " : std::string()) + "point " + std::to_string(k.point);
}

const VisibilityRow* findRow(const std::vector<VisibilityRow>& rows, const std::string& sign, const std::string& route,
                             int point, double t) {
  for (const auto& r : rows)
    if (r.sign == sign && r.route == route && r.point == point && r.time_s == t) return &r;
  return nullptr;
}

PlotSpec makePlot(const std::string& title, const std::string& x, const std::string& y) {
  PlotSpec p;
  p.title = title;
  p.x_label = x;
  p.y_label = y;
  return p;
}

double lastTime(const std::vector<VisibilityRow>& rows) {
  double t = 0;
  for (const auto& r : rows) t = std::max(t, r.time_s);
  return t;
}

}  // namespace

std::string base64Encode(const std::string& in) {
  static const char* tbl = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t v = (uint8_t(in[i]) << 16) | (uint8_t(in[i + 1]) << 8) | uint8_t(in[i + 2]);
    out += tbl[(v >> 18) & 63];
    out += tbl[(v >> 12) & 63];
    out += tbl[(v >> 6) & 63];
    out += tbl[v & 63];
  }
  if (i + 1 == in.size()) {
    const uint32_t v = uint8_t(in[i]) << 16;
    out += tbl[(v >> 18) & 63];
    out += tbl[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == in.size()) {
    const uint32_t v = (uint8_t(in[i]) << 16) | (uint8_t(in[i + 1]) << 8);
    out += tbl[(v >> 18) & 63];
    out += tbl[(v >> 12) & 63];
    out += tbl[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

std::string htmlEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      case '\'': o += "&#39;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string svgPlot(const PlotSpec& spec) {
  const int W = spec.width, H = spec.height;
  const double ml = 62, mr = 150, mt = 28, mb = 44;  // margins; legend on the right
  const double pw = W - ml - mr, ph = H - mt - mb;
  double xlo = kInfinity, xhi = -kInfinity, ylo = kInfinity, yhi = -kInfinity;
  const double log_floor = 1e-4;
  auto yval = [&](double y) { return spec.log_y ? std::log10(std::max(std::fabs(y), log_floor)) : y; };
  for (const auto& s : spec.series)
    for (const auto& [x, y] : s.xy) {
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      xlo = std::min(xlo, x);
      xhi = std::max(xhi, x);
      ylo = std::min(ylo, yval(y));
      yhi = std::max(yhi, yval(y));
    }
  if (spec.hline && std::isfinite(*spec.hline)) {
    ylo = std::min(ylo, yval(*spec.hline));
    yhi = std::max(yhi, yval(*spec.hline));
  }
  const bool empty = !(xhi >= xlo);
  if (empty) xlo = 0, xhi = 1, ylo = 0, yhi = 1;
  double nxlo, nxhi, nylo, nyhi;
  const std::vector<double> xt = niceTicks(xlo, xhi, &nxlo, &nxhi);
  std::vector<double> yt;
  if (spec.log_y) {
    nylo = std::floor(ylo);
    nyhi = std::ceil(yhi);
    if (nyhi <= nylo) nyhi = nylo + 1;
    for (double e = nylo; e <= nyhi + 1e-9; e += 1) yt.push_back(e);
  } else {
    yt = niceTicks(ylo, yhi, &nylo, &nyhi);
  }
  auto X = [&](double x) { return ml + (x - nxlo) / (nxhi - nxlo) * pw; };
  auto Y = [&](double yv) { return mt + ph - (yv - nylo) / (nyhi - nylo) * ph; };
  std::ostringstream o;
  o << "<svg class=\"plot\" width=\"" << W << "\" height=\"" << H << "\" viewBox=\"0 0 " << W << " " << H
    << "\" role=\"img\" aria-label=\"" << htmlEscape(spec.title) << "\">\n";
  o << "<text x=\"" << ml << "\" y=\"16\" class=\"pt\">" << htmlEscape(spec.title) << "</text>\n";
  o << "<rect x=\"" << ml << "\" y=\"" << mt << "\" width=\"" << pw << "\" height=\"" << ph
    << "\" fill=\"none\" stroke=\"#888\"/>\n";
  for (double t : xt) {
    const double x = X(t);
    o << "<line x1=\"" << x << "\" y1=\"" << mt << "\" x2=\"" << x << "\" y2=\"" << mt + ph
      << "\" stroke=\"#eee\"/><text x=\"" << x << "\" y=\"" << mt + ph + 14 << "\" class=\"tk\" text-anchor=\"middle\">"
      << fmt(t, 4) << "</text>\n";
  }
  for (double t : yt) {
    const double y = Y(t);
    const std::string label = spec.log_y ? fmt(std::pow(10.0, t), 3) : fmt(t, 4);
    o << "<line x1=\"" << ml << "\" y1=\"" << y << "\" x2=\"" << ml + pw << "\" y2=\"" << y
      << "\" stroke=\"#eee\"/><text x=\"" << ml - 5 << "\" y=\"" << y + 4 << "\" class=\"tk\" text-anchor=\"end\">"
      << label << "</text>\n";
  }
  o << "<text x=\"" << ml + pw / 2 << "\" y=\"" << H - 8 << "\" class=\"al\" text-anchor=\"middle\">"
    << htmlEscape(spec.x_label) << "</text>\n";
  o << "<text transform=\"translate(14," << mt + ph / 2 << ") rotate(-90)\" class=\"al\" text-anchor=\"middle\">"
    << htmlEscape(spec.y_label) << "</text>\n";
  if (spec.hline && std::isfinite(*spec.hline)) {
    const double y = Y(yval(*spec.hline));
    o << "<line x1=\"" << ml << "\" y1=\"" << y << "\" x2=\"" << ml + pw << "\" y2=\"" << y
      << "\" stroke=\"#C00\" stroke-dasharray=\"2,3\"/><text x=\"" << ml + pw - 4 << "\" y=\"" << y - 4
      << "\" class=\"tk\" text-anchor=\"end\" fill=\"#C00\">" << htmlEscape(spec.hline_label) << "</text>\n";
  }
  int li = 0;
  for (const auto& s : spec.series) {
    std::string pts;
    std::vector<std::pair<double, double>> dots;
    for (const auto& [x, y] : s.xy) {
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      const double px = X(x), py = Y(yval(y));
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.1f,%.1f ", px, py);
      pts += buf;
      dots.push_back({px, py});
    }
    const char* dash = s.dashed ? " stroke-dasharray=\"6,4\"" : s.dotted ? " stroke-dasharray=\"1,3\"" : "";
    if (!pts.empty())
      o << "<polyline points=\"" << pts << "\" fill=\"none\" stroke=\"" << s.colour << "\" stroke-width=\""
        << (s.dotted ? 1 : 1.8) << "\"" << dash << "/>\n";
    if (s.markers)
      for (const auto& [px, py] : dots)
        o << "<circle cx=\"" << px << "\" cy=\"" << py << "\" r=\"2.5\" fill=\"" << s.colour << "\"/>";
    // Legend entry.
    const double ly = mt + 10 + 15 * li++;
    o << "\n<line x1=\"" << ml + pw + 10 << "\" y1=\"" << ly << "\" x2=\"" << ml + pw + 34 << "\" y2=\"" << ly
      << "\" stroke=\"" << s.colour << "\" stroke-width=\"2\"" << dash << "/><text x=\"" << ml + pw + 38 << "\" y=\""
      << ly + 4 << "\" class=\"tk\">" << htmlEscape(s.label) << "</text>\n";
  }
  if (empty)
    o << "<text x=\"" << ml + pw / 2 << "\" y=\"" << mt + ph / 2 << "\" class=\"al\" text-anchor=\"middle\">no data</text>\n";
  o << "</svg>\n";
  return o.str();
}

std::vector<std::string> plainLanguageSummary(const std::vector<VisibilityRow>& rows) {
  std::vector<std::string> out;
  if (rows.empty()) return {"The study produced no rows."};
  const double t_end = lastTime(rows);
  const auto rendered = firstLossPerSign(rows, true);
  const auto classic = firstLossPerSign(rows, false);
  std::map<std::string, std::optional<SignLoss>> classic_of;
  for (const auto& [s, l] : classic) classic_of[s] = l;
  std::set<std::string> done;
  auto classicSentence = [&](const std::string& sign) -> std::string {
    const auto it = classic_of.find(sign);
    if (it == classic_of.end()) return "";
    if (!it->second) return " By the classic rule (V = C/K̄) it stays visible from every route point up to t = " +
                            fmtTime(t_end) + ".";
    const SignLoss& l = *it->second;
    const VisibilityRow* r = findRow(rows, sign, l.route, l.point, l.time_s);
    std::string why;
    if (r) why = r->obstructed ? " (line of sight obstructed)"
                               : " (V = " + fmt(r->visibility_m) + " m < distance " + fmt(r->distance_m) + " m)";
    return " By the classic rule (V = C/K̄, C = " + (r ? fmt(r->c_factor) : std::string("?")) +
           ") it is lost from route point " + std::to_string(l.point) + " at t = " + fmtTime(l.time_s) + why + ".";
  };
  for (const auto& [sign, loss] : rendered) {
    done.insert(sign);
    std::string s;
    if (!loss) {
      bool z_known = false;
      double z = 0;
      for (const auto& r : rows)
        if (r.sign == sign && r.has_rendered && !r.rendered_decision.empty()) z_known = true, z = r.decision_z;
      s = "Sign " + sign + " stays visible from every route point up to t = " + fmtTime(t_end) +
          (z_known ? " (rendered contrast above the threshold by at least " + fmt(z, 2) + " standard errors)."
                   : " (rendered contrast at or above the threshold).");
    } else {
      const VisibilityRow* r = findRow(rows, sign, loss->route, loss->point, loss->time_s);
      std::string why;
      if (r) why = renderedLossReason(*r);
      s = "Sign " + sign + " is lost from route point " + std::to_string(loss->point) + " at t = " +
          fmtTime(loss->time_s) + why + ".";
    }
    out.push_back(s + classicSentence(sign));
  }
  for (const auto& [sign, loss] : classic)
    if (!done.count(sign)) out.push_back("Sign " + sign + " has no rendered rows." + classicSentence(sign));

  for (int m = 0; m < 2; ++m) {
    const bool rend = m == 0;
    const auto aset = routePointAset(rows, rend);
    if (aset.empty()) continue;
    std::map<std::string, std::optional<PointAset>> worst;
    for (const auto& a : aset) {
      auto& w = worst[a.route];
      if (!w) w = a;
      if (a.aset_s && (!w->aset_s || *a.aset_s < *w->aset_s)) w = a;
    }
    for (const auto& [route, w] : worst) {
      const std::string metric = rend ? "rendered contrast" : "classic rule";
      if (w->aset_s)
        out.push_back("Route " + route + " (" + metric + "): ASET = " + fmtTime(*w->aset_s) + ", when route point " +
                      std::to_string(w->point) + " is the first to see no exit sign" +
                      (w->seen_until_s ? " (every point still saw one at " + fmtTime(*w->seen_until_s) +
                                             ": the loss lies between the two evaluated times)."
                                       : " (already at the first evaluated time)."));
      else
        out.push_back("Route " + route + " (" + metric + "): every route point sees at least one sign up to t = " +
                      fmtTime(t_end) + " (ASET > " + fmtTime(t_end) + ").");
    }
  }
  return out;
}

std::string buildHtmlReport(const ReportInput& in) {
  const auto& rows = in.rows;
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" << htmlEscape(in.title)
    << "</title>\n<style>\n"
       "body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;margin:2em auto;max-width:1100px;color:#222;"
       "line-height:1.4;padding:0 1em}\n"
       "h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}\n"
       ".summary li{margin:.3em 0}.lost{color:#A00}\n"
       "table{border-collapse:collapse;font-size:.85em}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
       "th{background:#f4f4f4}td.l,th.l{text-align:left}\n"
       "tr.no td.v{background:#fbe3e3}tr.yes td.v{background:#e3f4e3}\n"
       ".plot{display:block;margin:.5em 0}.pt{font-size:13px;font-weight:600}.tk{font-size:11px}.al{font-size:12px}\n"
       ".frames{display:flex;flex-wrap:wrap;gap:1em}.frame{border:1px solid #ddd;padding:.5em}"
       ".frame img{image-rendering:pixelated;max-width:520px;display:block}\n"
       ".note{color:#666;font-size:.9em}pre{background:#f7f7f7;padding:.6em;overflow:auto;font-size:.85em}\n"
       "</style>\n</head>\n<body>\n";
  h << "<h1>" << htmlEscape(in.title) << "</h1>\n";
  if (in.study.contains("name") && in.study["name"].is_string())
    h << "<p>Study <b>" << htmlEscape(in.study["name"].get<std::string>()) << "</b>.</p>\n";

  // Summary.
  h << "<h2 id=\"summary\">Summary</h2>\n<ul class=\"summary\">\n";
  for (const std::string& s : plainLanguageSummary(rows))
    h << "<li" << (s.find(" is lost") != std::string::npos || s.find("ASET = ") != std::string::npos ? " class=\"lost\"" : "")
      << ">" << htmlEscape(s) << "</li>\n";
  h << "</ul>\n<p class=\"note\">Classic: V = min(C/K̄, V<sub>max</sub>) with the path-averaged extinction K̄ along the "
       "line of sight (Jin; FDSVisMap), visible iff V ≥ distance. Rendered: luminance of the sign and of its "
       "surround as the observer sees them (spectral rendering with the smoke, cd/m²), Weber contrast "
       "C = (L<sub>sign</sub> − L<sub>bg</sub>)/L<sub>bg</sub> with its Monte Carlo standard error σ<sub>C</sub> "
       "(from independent renders of each view): visible only if |C| − zσ<sub>C</sub> ≥ δ<sub>c</sub>, not "
       "visible if |C| + zσ<sub>C</sub> &lt; δ<sub>c</sub>, otherwise indeterminate (also when the sign or its "
       "surround renders mostly dark, or both are dark: no signal); indeterminate and no signal count as not "
       "visible (ASET included). The rendered visibility distance is the Jin-equivalent "
       "d + ln((|C| − zσ<sub>C</sub>)/δ<sub>c</sub>)/K̄.</p>\n";

  const std::vector<std::string> signs = signsInOrder(rows);
  std::set<std::string> routes;
  for (const auto& r : rows) routes.insert(r.route);
  const bool several_routes = routes.size() > 1;

  // Per-sign plots.
  h << "<h2 id=\"signs\">Visibility against time, per sign</h2>\n";
  for (const std::string& sign : signs) {
    std::string type;
    for (const auto& r : rows)
      if (r.sign == sign && !r.sign_type.empty()) type = r.sign_type;
    h << "<h3>Sign " << htmlEscape(sign) << (type.empty() ? "" : " (" + htmlEscape(type) + ")") << "</h3>\n";
    const auto points = pickPoints(rows, sign, in.max_plot_points);
    PlotSpec vis = makePlot("Visibility distance, sign " + sign, "time (s)", "distance (m)");
    PlotSpec con = makePlot("Rendered contrast |C|, sign " + sign, "time (s)", "|C| (Weber)");
    con.log_y = true;
    double threshold = 0.05;
    for (size_t i = 0; i < points.size(); ++i) {
      const std::string colour = kPalette[i % 8];
      PlotSeries rv{pointName(points[i], several_routes) + " rendered", {}, colour};
      PlotSeries cv{pointName(points[i], several_routes) + " classic", {}, colour, true};
      PlotSeries dv{pointName(points[i], several_routes) + " distance", {}, colour, false, true, false};
      PlotSeries cc{pointName(points[i], several_routes), {}, colour};
      std::vector<const VisibilityRow*> sel;
      for (const auto& r : rows)
        if (r.sign == sign && r.route == points[i].route && r.point == points[i].point) sel.push_back(&r);
      std::sort(sel.begin(), sel.end(), [](auto a, auto b) { return a->time_s < b->time_s; });
      for (const VisibilityRow* r : sel) {
        if (r->has_rendered) {
          rv.xy.push_back({r->time_s, r->rendered_visibility_m});
          if (r->rendered_valid) cc.xy.push_back({r->time_s, std::fabs(r->contrast)});
          threshold = r->threshold;
        }
        if (r->has_classic) cv.xy.push_back({r->time_s, r->visibility_m});
        dv.xy.push_back({r->time_s, r->distance_m});
      }
      if (!rv.xy.empty()) vis.series.push_back(rv);
      if (!cv.xy.empty()) vis.series.push_back(cv);
      vis.series.push_back(dv);
      if (!cc.xy.empty()) con.series.push_back(cc);
    }
    con.hline = threshold;
    con.hline_label = "threshold " + fmt(threshold, 2);
    h << svgPlot(vis) << svgPlot(con);
  }

  // ASET along the route.
  h << "<h2 id=\"aset\">ASET along the route</h2>\n";
  {
    const double t_end = lastTime(rows);
    PlotSpec p = makePlot("ASET per route point (first time no sign is visible)", "route point", "ASET (s)");
    std::string table = "<table><tr><th class=\"l\">route</th><th>point</th><th>x</th><th>y</th><th>z</th>"
                        "<th>ASET rendered</th><th>ASET classic</th></tr>\n";
    std::map<PointKey, std::pair<std::string, std::string>> cells;
    std::map<PointKey, Vec3> pos;
    for (int m = 0; m < 2; ++m) {
      PlotSeries s{m == 0 ? "rendered" : "classic", {}, kPalette[m], m == 1};
      for (const auto& a : routePointAset(rows, m == 0)) {
        s.xy.push_back({double(a.point), a.aset_s ? *a.aset_s : t_end});
        const std::string v = a.aset_s ? fmt(*a.aset_s, 6) : "&gt; " + fmt(t_end, 6);
        (m == 0 ? cells[{a.route, a.point}].first : cells[{a.route, a.point}].second) = v;
        pos[{a.route, a.point}] = a.position;
      }
      if (!s.xy.empty()) p.series.push_back(s);
    }
    for (const auto& [k, v] : cells)
      table += "<tr><td class=\"l\">" + htmlEscape(k.route) + "</td><td>" + std::to_string(k.point) + "</td><td>" +
               fmt(pos[k].x) + "</td><td>" + fmt(pos[k].y) + "</td><td>" + fmt(pos[k].z) + "</td><td>" +
               (v.first.empty() ? "–" : v.first) + "</td><td>" + (v.second.empty() ? "–" : v.second) + "</td></tr>\n";
    table += "</table>\n";
    h << svgPlot(p) << "<p class=\"note\">Points that never lose every sign are drawn at the last time, "
      << htmlEscape(fmtTime(t_end)) << ".</p>\n" << table;
  }

  // Key frames.
  h << "<h2 id=\"frames\">Key frames</h2>\n";
  {
    std::vector<const VisibilityRow*> picks;
    auto add = [&](const VisibilityRow* r) {
      if (r && (!r->frame_false_colour.empty() || !r->frame_preview.empty()) &&
          std::find(picks.begin(), picks.end(), r) == picks.end() && int(picks.size()) < in.max_key_frames)
        picks.push_back(r);
    };
    const auto losses = firstLossPerSign(rows, true);
    for (const auto& [sign, loss] : losses) {
      // The loss point: first time, loss time, last time. Never lost: the farthest point, first and last.
      std::string route;
      int point = -1;
      if (loss) {
        route = loss->route;
        point = loss->point;
      } else {
        double far = -1;
        for (const auto& r : rows)
          if (r.sign == sign && r.distance_m > far) far = r.distance_m, route = r.route, point = r.point;
      }
      std::vector<const VisibilityRow*> sel;
      for (const auto& r : rows)
        if (r.sign == sign && r.route == route && r.point == point) sel.push_back(&r);
      std::sort(sel.begin(), sel.end(), [](auto a, auto b) { return a->time_s < b->time_s; });
      if (sel.empty()) continue;
      add(sel.front());
      if (loss) add(findRow(rows, sign, route, point, loss->time_s));
      add(sel.back());
    }
    for (const auto& r : rows) {  // any remaining frames, in order, if there is room
      if (int(picks.size()) >= in.max_key_frames) break;
      add(&r);
    }
    if (picks.empty()) h << "<p class=\"note\">The study wrote no frames.</p>\n";
    h << "<div class=\"frames\">\n";
    for (const VisibilityRow* r : picks) {
      h << "<div class=\"frame\"><div><b>" << htmlEscape(r->sign) << "</b> from " << htmlEscape(r->route) << " point "
        << r->point << ", t = " << htmlEscape(fmtTime(r->time_s)) << ": "
        << (r->rendered_valid ? htmlEscape(contrastText(*r) + " (" + renderedVerdict(*r) + ")") : htmlEscape(r->reason))
        << "</div>\n";
      for (const std::string* f : {&r->frame_false_colour, &r->frame_preview}) {
        if (f->empty()) continue;
        bool ok = false;
        const std::string bytes = readBinary(resolve(in.base_dir, *f), &ok);
        if (!ok || bytes.size() < 8 || bytes.compare(1, 3, "PNG") != 0) {
          h << "<p class=\"note\">(frame " << htmlEscape(*f) << " missing or not a PNG)</p>\n";
          continue;
        }
        h << "<img alt=\"" << htmlEscape(*f) << "\" src=\"data:image/png;base64," << base64Encode(bytes) << "\">\n";
      }
      h << "</div>\n";
    }
    h << "</div>\n";
  }

  // Method and parameters.
  h << "<h2 id=\"method\">Method and parameters</h2>\n";
  if (in.study.is_object() && !in.study.empty()) {
    h << "<table>\n";
    for (const auto& [k, v] : in.study.items())
      h << "<tr><th class=\"l\">" << htmlEscape(k) << "</th><td class=\"l\">"
        << htmlEscape(v.is_string() ? v.get<std::string>() : v.dump()) << "</td></tr>\n";
    h << "</table>\n";
  } else {
    h << "<p class=\"note\">No study metadata was recorded.</p>\n";
  }

  // Rows.
  h << "<h2 id=\"rows\">Rows</h2>\n<table>\n<tr><th>t (s)</th><th class=\"l\">route</th><th>point</th><th "
       "class=\"l\">sign</th><th>distance (m)</th><th>K̄ (1/m)</th><th>V classic (m)</th><th>classic</th>"
       "<th>L<sub>sign</sub> (cd/m²)</th><th>L<sub>bg</sub> (cd/m²)</th><th>C</th><th>σ<sub>C</sub></th>"
       "<th>rendered</th><th>V rendered "
       "(m)</th><th>veil (cd/m²)</th></tr>\n";
  int n = 0;
  for (const auto& r : rows) {
    if (n++ >= in.max_table_rows) break;
    const bool vis = r.visible(r.has_rendered);
    h << "<tr class=\"" << (vis ? "yes" : "no") << "\"><td>" << fmt(r.time_s, 6) << "</td><td class=\"l\">"
      << htmlEscape(r.route) << "</td><td>" << r.point << "</td><td class=\"l\">" << htmlEscape(r.sign) << "</td><td>"
      << fmt(r.distance_m) << "</td>";
    if (r.has_classic)
      h << "<td>" << fmt(r.k_mean) << "</td><td>" << fmt(r.visibility_m) << "</td><td class=\"v\">"
        << (r.classic_visible ? "visible" : r.obstructed ? "obstructed" : "lost") << "</td>";
    else
      h << "<td>–</td><td>–</td><td>–</td>";
    if (r.has_rendered && r.rendered_valid)
      h << "<td>" << fmt(r.l_sign) << "</td><td>" << fmt(r.l_bg) << "</td><td>" << fmt(r.contrast) << "</td><td>"
        << (r.noise_renders > 0 || r.contrast_stderr > 0 ? fmt(r.contrast_stderr, 2) : "–") << "</td><td class=\"v\""
        << (r.reason.empty() ? "" : " title=\"" + htmlEscape(r.reason) + "\"") << ">" << htmlEscape(renderedVerdict(r))
        << "</td><td>" << fmt(r.rendered_visibility_m) << "</td><td>" << (r.has_veiling ? fmt(r.veil_sign) : "–")
        << "</td>";
    else if (r.has_rendered)
      h << "<td colspan=\"7\" class=\"l\">" << htmlEscape(r.reason) << "</td>";
    else
      h << "<td>–</td><td>–</td><td>–</td><td>–</td><td>–</td><td>–</td><td>–</td>";
    h << "</tr>\n";
  }
  h << "</table>\n";
  if (int(rows.size()) > in.max_table_rows)
    h << "<p class=\"note\">" << rows.size() - in.max_table_rows << " more rows are in rows.csv / rows.json.</p>\n";
  h << "<p class=\"note\">Generated by smokevis. All data, plots and images are contained in this file.</p>\n";
  h << "</body>\n</html>\n";
  return h.str();
}

void writeHtmlReport(const ReportInput& input, const std::string& path) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InputError(path, "", "cannot write the report (does the folder exist?)");
  out << buildHtmlReport(input);
  if (!out) throw InputError(path, "", "write failed");
}

ReportInput reportInputFromFolder(const std::string& dir) {
  ReportInput in;
  in.base_dir = dir;
  const fs::path d(dir);
  if (!fs::is_directory(d)) throw InputError(dir, "", "not a folder; expected a study output folder with rows.json or rows.csv");
  if (fs::exists(d / "rows.json")) {
    RowsFile f = readRowsJson((d / "rows.json").string());
    in.rows = std::move(f.rows);
    in.study = f.study;
  } else if (fs::exists(d / "rows.csv")) {
    in.rows = readRowsCsv((d / "rows.csv").string());
    if (fs::exists(d / "study.json")) {
      try {
        in.study = nlohmann::json::parse(readInputFile((d / "study.json").string(), "the study file"));
      } catch (const nlohmann::json::exception& e) {  // parse_error, or out_of_range for 1e999
        throw InputError((d / "study.json").string(), "", std::string("malformed JSON: ") + e.what());
      }
    }
  } else {
    throw InputError(dir, "rows.json", "the folder has neither rows.json nor rows.csv");
  }
  if (in.study.is_object() && in.study.contains("name") && in.study["name"].is_string())
    in.title = "Visibility study: " + in.study["name"].get<std::string>();
  return in;
}

}  // namespace smokevis
