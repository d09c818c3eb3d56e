#include "study/visibility_classic.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/input_file.h"
#include "core/scene.h"
#include "core/json_parse.h"

namespace smokevis {

const char* signTypeName(SignType t) { return t == SignType::Emitting ? "emitting" : "reflecting"; }

bool Sign::facing(const Vec3& eye) const {
  if (omni) return true;
  const Vec3 d = eye - position;
  const float L = length(d);
  if (!(L > 0)) return false;
  const double cos_angle = double(dot(d, normal)) / (double(L) * double(length(normal)));
  return cos_angle > std::cos(double(half_angle_deg) * 3.14159265358979323846 / 180.0);
}

std::vector<Vec3> Route::points() const {
  std::vector<Vec3> out;
  if (polyline.empty()) return out;
  if (spacing <= 0 || polyline.size() == 1) return polyline;
  out.push_back(polyline[0]);
  double next = spacing;  // arc length of the next sample
  double s0 = 0;          // arc length at the start of the current segment
  for (size_t i = 1; i < polyline.size(); ++i) {
    const Vec3 a = polyline[i - 1], b = polyline[i];
    const double len = double(length(b - a));
    while (next < s0 + len - 1e-6 * spacing) {
      out.push_back(a + (b - a) * float((next - s0) / len));
      next += spacing;
    }
    s0 += len;
  }
  if (!(out.back() == polyline.back())) out.push_back(polyline.back());
  return out;
}

std::vector<ClassicRow> classicVisibility(const std::vector<Sign>& signs, const std::vector<Route>& routes,
                                          const std::vector<double>& times, const ExtinctionFn& K,
                                          const LineOfSightFn& los, const ClassicParams& params) {
  struct Obs {
    const Route* route;
    int point;
    Vec3 p;
  };
  std::vector<Obs> obs;
  for (const Route& r : routes) {
    const auto pts = r.points();
    for (size_t i = 0; i < pts.size(); ++i) obs.push_back({&r, int(i), pts[i]});
  }
  const size_t ns = signs.size(), no = obs.size();
  // Geometry does not change with time: masks once per (point, sign).
  std::vector<char> angle(no * ns), sight(no * ns);
  tbb::parallel_for(size_t(0), no * ns, [&](size_t i) {
    const Obs& o = obs[i / ns];
    const Sign& s = signs[i % ns];
    angle[i] = s.facing(o.p);
    sight[i] = !los || los(o.p, s.position);
  });
  std::vector<ClassicRow> rows(times.size() * no * ns);
  tbb::parallel_for(size_t(0), rows.size(), [&](size_t i) {
    const size_t ti = i / (no * ns), rest = i % (no * ns);
    const Obs& o = obs[rest / ns];
    const Sign& s = signs[rest % ns];
    const double t = times[ti];
    ClassicRow& r = rows[i];
    r.time_s = t;
    r.route = o.route->id;
    r.point = o.point;
    r.position = o.p;
    r.sign = s.id;
    r.sign_type = signTypeName(s.type);
    r.distance_m = double(length(s.position - o.p));
    r.k_mean = pathAveragedExtinction([&](const Vec3& p) { return K(p, t); }, o.p, s.position, params.step);
    r.c_factor = s.cFactor();
    r.visibility_m = jinVisibilityDistance(r.k_mean, r.c_factor, params.v_max);
    r.in_view_angle = angle[rest];
    r.line_of_sight = sight[rest];
    r.obstructed = !r.in_view_angle || !r.line_of_sight;
    r.classic_visible = !r.obstructed && r.visibility_m >= r.distance_m;
    r.line_of_sight_checked = bool(los);
    r.reason = classicReason(r);
  });
  return rows;
}

std::string classicReason(const ClassicRow& r) {
  if (r.classic_visible) return "";
  std::string s;
  const auto add = [&s](const std::string& what) { s += (s.empty() ? "" : "; ") + what; };
  if (!r.line_of_sight) add("line of sight blocked by scene geometry");
  if (!r.in_view_angle) add("outside the sign's viewing angle");
  if (!(r.visibility_m >= r.distance_m)) {
    char b[96];
    std::snprintf(b, sizeof b, "smoke: V = %.3g m < distance %.3g m", r.visibility_m, r.distance_m);
    add(b);
  }
  return s;
}

std::vector<ClassicPointAset> classicPointAset(const std::vector<ClassicRow>& rows) {
  return pointAsetFromSamples(rows.size(), [&](size_t i, AsetSample& s) {
    const ClassicRow& r = rows[i];
    s = {r.route, r.point, r.position, r.time_s, r.classic_visible};
    return true;
  });
}

std::vector<RouteAset> classicRouteAset(const std::vector<ClassicRow>& rows) {
  return routeAset(classicPointAset(rows));
}

namespace {
std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}
std::string quoted(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}
}  // namespace

std::string classicRowsCsv(const std::vector<ClassicRow>& rows) {
  std::string s =
      "time_s,route,point,x,y,z,sign,sign_type,distance_m,k_mean,c_factor,visibility_m,in_view_angle,line_of_sight,"
      "obstructed,classic_visible,line_of_sight_checked,reason\n";
  for (const ClassicRow& r : rows) {
    s += num(r.time_s) + "," + quoted(r.route) + "," + std::to_string(r.point) + "," + num(r.position.x) + "," +
         num(r.position.y) + "," + num(r.position.z) + "," + quoted(r.sign) + "," + r.sign_type + "," +
         num(r.distance_m) + "," + num(r.k_mean) + "," + num(r.c_factor) + "," + num(r.visibility_m) + "," +
         (r.in_view_angle ? "1" : "0") + "," + (r.line_of_sight ? "1" : "0") + "," + (r.obstructed ? "1" : "0") +
         "," + (r.classic_visible ? "1" : "0") + "," + (r.line_of_sight_checked ? "1" : "0") + "," + quoted(r.reason) + "\n";
  }
  return s;
}

nlohmann::json classicRowsJson(const std::vector<ClassicRow>& rows) {
  nlohmann::json j;
  j["format"] = "smokevis-visibility-classic/1";
  auto& jr = j["rows"] = nlohmann::json::array();
  for (const ClassicRow& r : rows)
    jr.push_back({{"time_s", r.time_s},
                  {"route", r.route},
                  {"point", r.point},
                  {"position", {r.position.x, r.position.y, r.position.z}},
                  {"sign", r.sign},
                  {"sign_type", r.sign_type},
                  {"distance_m", r.distance_m},
                  {"k_mean", r.k_mean},
                  {"c_factor", r.c_factor},
                  {"visibility_m", r.visibility_m},
                  {"in_view_angle", r.in_view_angle},
                  {"line_of_sight", r.line_of_sight},
                  {"obstructed", r.obstructed},
                  {"classic_visible", r.classic_visible},
                  {"line_of_sight_checked", r.line_of_sight_checked},
                  {"reason", r.reason}});
  auto& ja = j["aset"]["points"] = nlohmann::json::array();
  for (const ClassicPointAset& a : classicPointAset(rows))
    ja.push_back({{"route", a.route},
                  {"point", a.point},
                  {"position", {a.position.x, a.position.y, a.position.z}},
                  {"aset_s", optionalJson(a.aset_s)},
                  {"seen_until_s", optionalJson(a.seen_until_s)}});
  auto& jrt = j["aset"]["routes"] = nlohmann::json::array();
  for (const RouteAset& a : classicRouteAset(rows))
    jrt.push_back({{"route", a.route}, {"aset_s", optionalJson(a.aset_s)}, {"seen_until_s", optionalJson(a.seen_until_s)}});
  return j;
}

// ------------------------------------------------------------------------------ signs/routes file

namespace {

using json = nlohmann::json;

void allowOnly(const json& j, const std::string& file, const std::string& path, std::initializer_list<const char*> keys) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool ok = false;
    for (const char* k : keys) ok = ok || it.key() == k;
    if (!ok) {
      std::string list;
      for (const char* k : keys) list += std::string(list.empty() ? "" : ", ") + k;
      throw InputError(file, path + "/" + it.key(), "unknown field (expected one of: " + list + ")");
    }
  }
}

Vec3 vec3(const json& j, const std::string& file, const std::string& path) {
  if (!j.is_array() || j.size() != 3)
    throw InputError(file, path, "expected [x, y, z] (three numbers, metres)");
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    if (!j[size_t(i)].is_number()) throw InputError(file, path + "/" + std::to_string(i), "expected a number");
    const double x = j[size_t(i)].get<double>();
    if (!(std::fabs(x) <= kMaxSceneCoordinate))
      throw InputError(file, path + "/" + std::to_string(i), "expected a finite coordinate within 1e7 m of the origin");
    v[i] = float(x);
  }
  return v;
}

float number(const json& j, const std::string& file, const std::string& path, float lo, float hi) {
  if (!j.is_number()) throw InputError(file, path, "expected a number");
  const float v = j.get<float>();
  if (!(v >= lo && v <= hi))
    throw InputError(file, path, "expected a number in [" + num(lo) + ", " + num(hi) + "], got " + num(v));
  return v;
}

std::string string(const json& j, const std::string& file, const std::string& path) {
  if (!j.is_string() || j.get<std::string>().empty()) throw InputError(file, path, "expected a non-empty string");
  return j.get<std::string>();
}

}  // namespace

SignsRoutes parseSignsRoutes(const json& j, const std::string& file) {
  if (!j.is_object()) throw InputError(file, "", "expected a JSON object with \"signs\" and \"routes\"");
  allowOnly(j, file, "", {"format", "signs", "routes", "v_max", "step", "up", "comment"});
  if (j.contains("format") && j["format"] != "smokevis-signs-routes/1")
    throw InputError(file, "/format", "expected \"smokevis-signs-routes/1\"");
  SignsRoutes sr;
  if (j.contains("v_max")) sr.params.v_max = number(j["v_max"], file, "/v_max", 1e-3f, 1e4f);
  if (j.contains("step")) sr.params.step = number(j["step"], file, "/step", 1e-4f, 10.0f);
  Vec3 up{0, 0, 1};  // FDS coordinates: z up
  if (j.contains("up")) {
    up = vec3(j["up"], file, "/up");
    if (!(length(up) > 0)) throw InputError(file, "/up", "expected a non-zero vector");
    up = normalize(up);
  }
  if (!j.contains("signs") || !j["signs"].is_array() || j["signs"].empty())
    throw InputError(file, "/signs", "expected a non-empty array of signs");
  for (size_t i = 0; i < j["signs"].size(); ++i) {
    const json& s = j["signs"][i];
    const std::string p = "/signs/" + std::to_string(i);
    if (!s.is_object()) throw InputError(file, p, "expected an object");
    allowOnly(s, file, p, {"id", "type", "position", "normal", "omni", "half_angle_deg", "c", "object", "comment"});
    Sign sign;
    if (!s.contains("id")) throw InputError(file, p + "/id", "missing");
    sign.id = string(s["id"], file, p + "/id");
    for (const Sign& o : sr.signs)
      if (o.id == sign.id) throw InputError(file, p + "/id", "duplicate sign id '" + sign.id + "'");
    const std::string type = s.contains("type") ? string(s["type"], file, p + "/type") : "";
    if (type == "emitting")
      sign.type = SignType::Emitting;
    else if (type == "reflecting")
      sign.type = SignType::Reflecting;
    else
      throw InputError(file, p + "/type", "expected \"emitting\" (C = 8) or \"reflecting\" (C = 3)");
    if (!s.contains("position")) throw InputError(file, p + "/position", "missing");
    sign.position = vec3(s["position"], file, p + "/position");
    if (s.contains("omni")) {
      if (!s["omni"].is_boolean()) throw InputError(file, p + "/omni", "expected true or false");
      sign.omni = s["omni"].get<bool>();
    }
    if (s.contains("normal")) {
      sign.normal = vec3(s["normal"], file, p + "/normal");
      if (!(length(sign.normal) > 0)) throw InputError(file, p + "/normal", "expected a non-zero vector");
      sign.normal = normalize(sign.normal);
    } else if (!sign.omni) {
      throw InputError(file, p + "/normal", "missing: give the sign's facing direction, or \"omni\": true");
    }
    if (s.contains("half_angle_deg")) sign.half_angle_deg = number(s["half_angle_deg"], file, p + "/half_angle_deg", 0.01f, 180.0f);
    if (s.contains("c")) sign.c = number(s["c"], file, p + "/c", 0.01f, 100.0f);
    if (s.contains("object")) sign.object = string(s["object"], file, p + "/object");
    sr.signs.push_back(sign);
  }
  if (!j.contains("routes") || !j["routes"].is_array() || j["routes"].empty())
    throw InputError(file, "/routes", "expected a non-empty array of routes");
  for (size_t i = 0; i < j["routes"].size(); ++i) {
    const json& r = j["routes"][i];
    const std::string p = "/routes/" + std::to_string(i);
    if (!r.is_object()) throw InputError(file, p, "expected an object");
    allowOnly(r, file, p, {"id", "points", "spacing", "eye_height", "comment"});
    Route route;
    route.id = r.contains("id") ? string(r["id"], file, p + "/id") : "route" + std::to_string(i);
    if (r.contains("spacing")) route.spacing = number(r["spacing"], file, p + "/spacing", 0.0f, 1e4f);
    // eye_height: the points are on the floor; lift them by this along "up".
    const float eye = r.contains("eye_height") ? number(r["eye_height"], file, p + "/eye_height", 0.0f, 10.0f) : 0.0f;
    if (!r.contains("points") || !r["points"].is_array() || r["points"].empty())
      throw InputError(file, p + "/points", "expected a non-empty array of [x, y, z] observer positions");
    for (size_t k = 0; k < r["points"].size(); ++k)
      route.polyline.push_back(vec3(r["points"][k], file, p + "/points/" + std::to_string(k)) + up * eye);
    if (route.spacing > 0) {
      double len = 0;
      for (size_t k = 1; k < route.polyline.size(); ++k) len += double(length(route.polyline[k] - route.polyline[k - 1]));
      if (len / double(route.spacing) > double(kMaxRoutePoints)) {
        char msg[200];
        std::snprintf(msg, sizeof msg, "spacing %g m puts %.3g observer points on this %.4g m route; at most %d are accepted",
                      double(route.spacing), len / double(route.spacing), len, kMaxRoutePoints);
        throw InputError(file, p + "/spacing", msg);
      }
    }
    sr.routes.push_back(route);
  }
  return sr;
}

SignsRoutes loadSignsRoutes(const std::string& path) {
  const std::string text = readInputFile(path, "the signs/routes file");
  json j;
  try {
    j = parseJsonRejectingDuplicates(text, path);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for 1e999
    throw InputError(path, "", std::string("malformed JSON: ") + e.what());
  }
  return parseSignsRoutes(j, path);
}

}  // namespace smokevis
