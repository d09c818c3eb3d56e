#include "study/visibility_rows.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>
#include <variant>

#include "core/error.h"
#include "core/input_file.h"
#include "study/visibility_classic.h"

namespace smokevis {

namespace {

// Column table: name and member (position is split into x, y, z).
using Member = std::variant<double VisibilityRow::*, bool VisibilityRow::*, int VisibilityRow::*,
                            std::string VisibilityRow::*, int /* position component */>;
struct Column {
  const char* name;
  Member m;
  // A measurement column of one metric: written empty (CSV) / null (JSON) when the row does not
  // have that metric, rather than a placeholder number such as τ = 1 that reads as a result.
  bool VisibilityRow::*only_if = nullptr;
};
const std::vector<Column>& columns() {
  static const std::vector<Column> c = {
      {"time_s", &VisibilityRow::time_s},
      {"route", &VisibilityRow::route},
      {"point", &VisibilityRow::point},
      {"x", 0},
      {"y", 1},
      {"z", 2},
      {"sign", &VisibilityRow::sign},
      {"sign_type", &VisibilityRow::sign_type},
      {"distance_m", &VisibilityRow::distance_m},
      {"has_classic", &VisibilityRow::has_classic},
      {"k_mean", &VisibilityRow::k_mean, &VisibilityRow::has_classic},
      {"c_factor", &VisibilityRow::c_factor, &VisibilityRow::has_classic},
      {"visibility_m", &VisibilityRow::visibility_m, &VisibilityRow::has_classic},
      {"obstructed", &VisibilityRow::obstructed},
      {"classic_visible", &VisibilityRow::classic_visible},
      {"has_rendered", &VisibilityRow::has_rendered},
      {"rendered_valid", &VisibilityRow::rendered_valid},
      {"l_sign", &VisibilityRow::l_sign, &VisibilityRow::has_rendered},
      {"l_bg", &VisibilityRow::l_bg, &VisibilityRow::has_rendered},
      {"contrast", &VisibilityRow::contrast, &VisibilityRow::has_rendered},
      {"contrast_stderr", &VisibilityRow::contrast_stderr, &VisibilityRow::has_rendered},
      {"threshold", &VisibilityRow::threshold, &VisibilityRow::has_rendered},
      {"rendered_visible", &VisibilityRow::rendered_visible},
      {"rendered_decision", &VisibilityRow::rendered_decision},
      {"decision_z", &VisibilityRow::decision_z, &VisibilityRow::has_rendered},
      {"noise_renders", &VisibilityRow::noise_renders},
      {"has_veiling", &VisibilityRow::has_veiling},
      {"veil_sign", &VisibilityRow::veil_sign, &VisibilityRow::has_veiling},
      {"veil_bg", &VisibilityRow::veil_bg, &VisibilityRow::has_veiling},
      {"transmittance", &VisibilityRow::transmittance, &VisibilityRow::has_veiling},
      {"rendered_visibility_m", &VisibilityRow::rendered_visibility_m, &VisibilityRow::has_rendered},
      {"reason", &VisibilityRow::reason},
      {"frame_false_colour", &VisibilityRow::frame_false_colour},
      {"frame_preview", &VisibilityRow::frame_preview},
      {"frame_exr", &VisibilityRow::frame_exr},
  };
  return c;
}

std::string formatNumber(double v) {
  if (!std::isfinite(v)) v = 0;  // records never carry NaN/Inf (writers sanitise)
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::string csvQuote(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

// Splits one CSV record (RFC 4180 quoting) starting at text[pos]; advances pos past the line end.
bool csvRecord(const std::string& text, size_t& pos, std::vector<std::string>& out) {
  out.clear();
  if (pos >= text.size()) return false;
  std::string cur;
  bool quoted = false;
  while (pos < text.size()) {
    const char c = text[pos++];
    if (quoted) {
      if (c == '"') {
        if (pos < text.size() && text[pos] == '"') {
          cur += '"';
          ++pos;
        } else {
          quoted = false;
        }
      } else {
        cur += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && pos < text.size() && text[pos] == '\n') ++pos;
      break;
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return true;
}

double parseNumber(const std::string& s, const std::string& file, const std::string& field) {
  try {
    size_t used = 0;
    const double v = std::stod(s, &used);
    if (used != s.size() || !std::isfinite(v)) throw std::invalid_argument("");
    return v;
  } catch (const std::exception&) {
    throw InputError(file, field, "expected a finite number, got '" + s + "'");
  }
}

bool parseBool(const std::string& s, const std::string& file, const std::string& field) {
  if (s == "1" || s == "true") return true;
  if (s == "0" || s == "false" || s.empty()) return false;
  throw InputError(file, field, "expected 0 or 1, got '" + s + "'");
}

void setFromText(VisibilityRow& r, const Column& c, const std::string& v, const std::string& file,
                 const std::string& field) {
  if (c.only_if && v.empty()) return;  // a metric the row does not have: the default stays
  std::visit(
      [&](auto m) {
        using M = decltype(m);
        if constexpr (std::is_same_v<M, double VisibilityRow::*>) r.*m = parseNumber(v, file, field);
        else if constexpr (std::is_same_v<M, bool VisibilityRow::*>) r.*m = parseBool(v, file, field);
        else if constexpr (std::is_same_v<M, int VisibilityRow::*>) r.*m = int(parseNumber(v, file, field));
        else if constexpr (std::is_same_v<M, std::string VisibilityRow::*>) r.*m = v;
        else r.position[m] = float(parseNumber(v, file, field));
      },
      c.m);
}

std::string toText(const VisibilityRow& r, const Column& c) {
  if (c.only_if && !(r.*c.only_if)) return "";
  return std::visit(
      [&](auto m) -> std::string {
        using M = decltype(m);
        if constexpr (std::is_same_v<M, double VisibilityRow::*>) return formatNumber(r.*m);
        else if constexpr (std::is_same_v<M, bool VisibilityRow::*>) return (r.*m) ? "1" : "0";
        else if constexpr (std::is_same_v<M, int VisibilityRow::*>) return std::to_string(r.*m);
        else if constexpr (std::is_same_v<M, std::string VisibilityRow::*>) return csvQuote(r.*m);
        else return formatNumber(r.position[m]);
      },
      c.m);
}

double finiteOr0(double v) { return std::isfinite(v) ? v : 0.0; }

std::string readFile(const std::string& path) { return readInputFile(path, "the file"); }

void writeFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InputError(path, "", "cannot write the file (does the folder exist?)");
  out << text;
  if (!out) throw InputError(path, "", "write failed");
}

}  // namespace

double renderedVisibilityDistance(double contrast, double threshold, double distance_m, double k_mean,
                                  double v_max) {
  const double c = std::fabs(contrast);
  if (!(threshold > 0) || !std::isfinite(c)) return 0.0;
  if (!(k_mean > 0)) return c >= threshold ? v_max : 0.0;
  if (c <= 0) return 0.0;
  const double s = distance_m + std::log(c / threshold) / k_mean;
  return std::clamp(s, 0.0, v_max);
}

VisibilityRow visibilityRowFromClassic(const ClassicRow& c) {
  VisibilityRow r;
  r.time_s = c.time_s;
  r.route = c.route;
  r.point = c.point;
  r.position = c.position;
  r.sign = c.sign;
  r.sign_type = c.sign_type;
  r.distance_m = c.distance_m;
  r.has_classic = true;
  r.k_mean = c.k_mean;
  r.c_factor = c.c_factor;
  r.visibility_m = c.visibility_m;
  r.obstructed = c.obstructed;
  r.classic_visible = c.classic_visible;
  return r;
}

std::vector<VisibilityRow> visibilityRowsFromClassic(const std::vector<ClassicRow>& rows) {
  std::vector<VisibilityRow> out;
  out.reserve(rows.size());
  for (const ClassicRow& c : rows) out.push_back(visibilityRowFromClassic(c));
  return out;
}

const std::vector<std::string>& csvColumns() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const Column& c : columns()) n.push_back(c.name);
    return n;
  }();
  return names;
}

std::string rowsToCsv(const std::vector<VisibilityRow>& rows) {
  std::string s;
  for (size_t i = 0; i < columns().size(); ++i) {
    if (i) s += ',';
    s += columns()[i].name;
  }
  s += "\n";
  for (const VisibilityRow& r : rows) {
    for (size_t i = 0; i < columns().size(); ++i) {
      if (i) s += ',';
      s += toText(r, columns()[i]);
    }
    s += "\n";
  }
  return s;
}

void writeRowsCsv(const std::vector<VisibilityRow>& rows, const std::string& path) { writeFile(path, rowsToCsv(rows)); }

nlohmann::json rowToJson(const VisibilityRow& r) {
  nlohmann::json j = nlohmann::json::object();
  for (const Column& c : columns())
    if (c.only_if && !(r.*c.only_if))
      j[c.name] = nullptr;
    else
      std::visit(
          [&](auto m) {
            using M = decltype(m);
            if constexpr (std::is_same_v<M, double VisibilityRow::*>) j[c.name] = finiteOr0(r.*m);
            else if constexpr (std::is_same_v<M, bool VisibilityRow::*>) j[c.name] = bool(r.*m);
            else if constexpr (std::is_same_v<M, int VisibilityRow::*>) j[c.name] = r.*m;
            else if constexpr (std::is_same_v<M, std::string VisibilityRow::*>) j[c.name] = r.*m;
            else j[c.name] = finiteOr0(r.position[m]);
          },
          c.m);
  return j;
}

nlohmann::json rowsToJson(const RowsFile& file) {
  nlohmann::json j;
  j["format"] = "smokevis-visibility-rows/1";
  j["study"] = file.study;
  j["rows"] = nlohmann::json::array();
  for (const VisibilityRow& r : file.rows) j["rows"].push_back(rowToJson(r));
  return j;
}

void writeRowsJson(const RowsFile& file, const std::string& path) { writeFile(path, rowsToJson(file).dump(1) + "\n"); }

RowsFile rowsFromJson(const nlohmann::json& j, const std::string& file) {
  if (!j.is_object()) throw InputError(file, "/", "expected a JSON object with \"rows\"");
  if (j.contains("format") && j["format"] != "smokevis-visibility-rows/1")
    throw InputError(file, "/format", "expected \"smokevis-visibility-rows/1\"");
  if (!j.contains("rows") || !j["rows"].is_array()) throw InputError(file, "/rows", "expected an array of rows");
  RowsFile out;
  if (j.contains("study")) out.study = j["study"];
  const auto& arr = j["rows"];
  for (size_t i = 0; i < arr.size(); ++i) {
    const auto& o = arr[i];
    const std::string base = "/rows/" + std::to_string(i);
    if (!o.is_object()) throw InputError(file, base, "expected an object");
    VisibilityRow r;
    for (const Column& c : columns()) {
      if (!o.contains(c.name) || (c.only_if && o[c.name].is_null())) continue;  // missing fields keep their defaults
      const auto& v = o[c.name];
      const std::string field = base + "/" + c.name;
      std::visit(
          [&](auto m) {
            using M = decltype(m);
            if constexpr (std::is_same_v<M, std::string VisibilityRow::*>) {
              if (!v.is_string()) throw InputError(file, field, "expected a string");
              r.*m = v.get<std::string>();
            } else if constexpr (std::is_same_v<M, bool VisibilityRow::*>) {
              if (!v.is_boolean()) throw InputError(file, field, "expected true or false");
              r.*m = v.get<bool>();
            } else {
              if (!v.is_number()) throw InputError(file, field, "expected a number");
              const double d = v.get<double>();
              if (!std::isfinite(d)) throw InputError(file, field, "expected a finite number");
              if constexpr (std::is_same_v<M, double VisibilityRow::*>) r.*m = d;
              else if constexpr (std::is_same_v<M, int VisibilityRow::*>) r.*m = int(d);
              else r.position[m] = float(d);
            }
          },
          c.m);
    }
    out.rows.push_back(std::move(r));
  }
  return out;
}

RowsFile readRowsJson(const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(readFile(path));
  } catch (const nlohmann::json::exception& e) {  // parse_error, or out_of_range for 1e999
    throw InputError(path, "", std::string("malformed JSON: ") + e.what());
  }
  return rowsFromJson(j, path);
}

std::vector<VisibilityRow> rowsFromCsv(const std::string& text, const std::string& file) {
  size_t pos = 0;
  std::vector<std::string> header, rec;
  if (!csvRecord(text, pos, header)) throw InputError(file, "line 1", "empty file; expected a header line");
  std::vector<int> col_of(header.size(), -1);
  for (size_t i = 0; i < header.size(); ++i) {
    for (size_t c = 0; c < columns().size(); ++c)
      if (header[i] == columns()[c].name) col_of[i] = int(c);
    if (col_of[i] < 0) throw InputError(file, "line 1", "unknown column '" + header[i] + "'");
  }
  std::vector<VisibilityRow> rows;
  int line = 1;
  while (csvRecord(text, pos, rec)) {
    ++line;
    if (rec.size() == 1 && rec[0].empty()) continue;  // blank line
    if (rec.size() != header.size())
      throw InputError(file, "line " + std::to_string(line),
                       "expected " + std::to_string(header.size()) + " fields, got " + std::to_string(rec.size()));
    VisibilityRow r;
    for (size_t i = 0; i < rec.size(); ++i)
      setFromText(r, columns()[col_of[i]], rec[i], file, "line " + std::to_string(line) + ", " + header[i]);
    rows.push_back(std::move(r));
  }
  return rows;
}

std::vector<VisibilityRow> readRowsCsv(const std::string& path) { return rowsFromCsv(readFile(path), path); }

std::vector<PointAset> pointAsetFromSamples(size_t n, const std::function<bool(size_t, AsetSample&)>& sample) {
  // (route, point) -> time -> any sign visible
  std::map<std::pair<std::string, int>, std::map<double, bool>> seen;
  std::map<std::pair<std::string, int>, Vec3> where;
  std::vector<std::pair<std::string, int>> order;
  AsetSample r;
  for (size_t i = 0; i < n; ++i) {
    if (!sample(i, r)) continue;
    auto key = std::make_pair(r.route, r.point);
    if (!where.count(key)) {
      where[key] = r.position;
      order.push_back(key);
    }
    bool& any = seen[key][r.time_s];
    any = any || r.visible;
  }
  std::vector<PointAset> out;
  for (const auto& key : order) {
    PointAset a;
    a.route = key.first;
    a.point = key.second;
    a.position = where[key];
    std::optional<double> previous;
    for (const auto& [t, any] : seen[key]) {
      if (!any) {
        a.aset_s = t;
        a.seen_until_s = previous;
        break;
      }
      previous = t;
    }
    out.push_back(a);
  }
  return out;
}

std::string asetLine(const std::optional<double>& aset_s, const std::optional<double>& seen_until_s) {
  char buf[200];
  if (aset_s && seen_until_s)
    std::snprintf(buf, sizeof buf,
                  "ASET %.2f s (first time a route point sees no sign; all saw one at %.2f s, so the loss lies "
                  "between the two)",
                  *aset_s, *seen_until_s);
  else if (aset_s)
    std::snprintf(buf, sizeof buf, "ASET %.2f s (a route point sees no sign at the first time already)", *aset_s);
  else
    std::snprintf(buf, sizeof buf, "every route point sees a sign at every time");
  return buf;
}

std::vector<RouteAset> routeAset(const std::vector<PointAset>& points) {
  std::vector<RouteAset> out;
  for (const PointAset& a : points) {
    auto it = std::find_if(out.begin(), out.end(), [&](const RouteAset& e) { return e.route == a.route; });
    if (it == out.end()) {
      out.push_back(RouteAset{a.route, std::nullopt, std::nullopt});
      it = out.end() - 1;
    }
    if (a.aset_s && (!it->aset_s || *a.aset_s < *it->aset_s)) {
      it->aset_s = a.aset_s;
      it->seen_until_s = a.seen_until_s;
    }
  }
  return out;
}

std::vector<PointAset> routePointAset(const std::vector<VisibilityRow>& rows, bool rendered) {
  std::vector<PointAset> out = pointAsetFromSamples(rows.size(), [&](size_t i, AsetSample& s) {
    const VisibilityRow& r = rows[i];
    if (rendered ? !r.has_rendered : !r.has_classic) return false;
    s = {r.route, r.point, r.position, r.time_s, r.visible(rendered)};
    return true;
  });
  std::sort(out.begin(), out.end(),
            [](const PointAset& a, const PointAset& b) { return std::tie(a.route, a.point) < std::tie(b.route, b.point); });
  return out;
}

std::vector<std::pair<std::string, std::optional<SignLoss>>> firstLossPerSign(const std::vector<VisibilityRow>& rows,
                                                                              bool rendered) {
  std::vector<std::pair<std::string, std::optional<SignLoss>>> out;
  std::map<std::string, size_t> index;
  for (const VisibilityRow& r : rows) {
    if (rendered ? !r.has_rendered : !r.has_classic) continue;
    if (!index.count(r.sign)) {
      index[r.sign] = out.size();
      out.push_back({r.sign, std::nullopt});
    }
    if (r.visible(rendered)) continue;
    auto& loss = out[index[r.sign]].second;
    if (!loss || r.time_s < loss->time_s || (r.time_s == loss->time_s && r.point < loss->point))
      loss = SignLoss{r.sign, r.route, r.point, r.time_s};
  }
  return out;
}

}  // namespace smokevis
