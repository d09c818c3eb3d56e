#include "study/study.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/input_file.h"
#include "core/scene.h"
#include "core/json_parse.h"
#include "study/visibility_classic.h"

namespace smokevis {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Validation helpers: every failure names the file and the JSON pointer of the offending value.
struct Validator {
  std::string file;

  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw InputError(file, path.empty() ? "/" : path, what);
  }
  void allowOnly(const json& obj, const std::string& path, std::initializer_list<const char*> keys) const {
    if (!obj.is_object()) fail(path, "expected an object");
    for (auto it = obj.begin(); it != obj.end(); ++it) {
      bool ok = false;
      for (const char* k : keys) ok = ok || it.key() == k;
      if (!ok) {
        std::string list;
        for (const char* k : keys) list += (list.empty() ? "" : ", ") + std::string(k);
        fail(path + "/" + it.key(), "unknown field; allowed here: " + list);
      }
    }
  }
  double number(const json& v, const std::string& path) const {
    if (!v.is_number()) fail(path, "expected a number, got " + std::string(v.type_name()));
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(path, "expected a finite number (NaN and infinities are not allowed)");
    return d;
  }
  double number(const json& v, const std::string& path, double lo, double hi) const {
    const double d = number(v, path);
    if (d < lo || d > hi) {
      std::ostringstream m;
      m << "expected a number in [" << lo << ", " << hi << "], got " << d;
      fail(path, m.str());
    }
    return d;
  }
  int64_t integer(const json& v, const std::string& path, int64_t lo, int64_t hi) const {
    const double d = number(v, path);
    if (d != std::floor(d)) fail(path, "expected an integer");
    if (d < double(lo) || d > double(hi))
      fail(path, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return int64_t(d);
  }
  std::string string(const json& v, const std::string& path) const {
    if (!v.is_string()) fail(path, "expected a string, got " + std::string(v.type_name()));
    return v.get<std::string>();
  }
  bool boolean(const json& v, const std::string& path) const {
    if (!v.is_boolean()) fail(path, "expected true or false");
    return v.get<bool>();
  }
  Vec3 vec3(const json& v, const std::string& path) const {
    if (!v.is_array() || v.size() != 3) fail(path, "expected an array of 3 numbers [x, y, z]");
    Vec3 r;
    for (int i = 0; i < 3; ++i) {
      const double d = number(v[i], path + "/" + std::to_string(i));
      if (std::fabs(d) > kMaxSceneCoordinate) fail(path + "/" + std::to_string(i), "coordinate beyond 1e7 m");
      r[i] = float(d);
    }
    return r;
  }
};

CameraKey parseCameraKey(const Validator& V, const json& k, const std::string& path, bool keyed) {
  if (keyed)
    V.allowOnly(k, path, {"t", "position", "look_at", "direction", "up", "vfov_degrees"});
  else
    V.allowOnly(k, path, {"position", "look_at", "direction", "up", "vfov_degrees"});
  CameraKey key;
  if (keyed) {
    if (!k.contains("t")) V.fail(path + "/t", "missing: the key's simulation time in seconds");
    key.t = V.number(k["t"], path + "/t", 0, 1e9);
  }
  if (!k.contains("position")) V.fail(path + "/position", "missing: the camera position [x, y, z] in metres");
  key.position = V.vec3(k["position"], path + "/position");
  const bool has_look = k.contains("look_at"), has_dir = k.contains("direction");
  if (has_look == has_dir)
    V.fail(path, "give exactly one of look_at (a point) or direction (a vector) for the orientation");
  Vec3 fwd = has_look ? V.vec3(k["look_at"], path + "/look_at") - key.position
                      : V.vec3(k["direction"], path + "/direction");
  if (!(length(fwd) > 1e-6f))
    V.fail(path + (has_look ? "/look_at" : "/direction"),
           has_look ? "look_at coincides with position; the camera has no viewing direction"
                    : "direction is the zero vector");
  key.forward = normalize(fwd);
  if (k.contains("up")) key.up = V.vec3(k["up"], path + "/up");
  if (!(length(key.up) > 1e-6f)) V.fail(path + "/up", "up is the zero vector");
  key.up = normalize(key.up);
  if (length(cross(key.up, key.forward)) < 1e-3f)
    V.fail(path + "/up", "up is parallel to the viewing direction; choose an up vector across it");
  if (k.contains("vfov_degrees")) key.vfov_degrees = float(V.number(k["vfov_degrees"], path + "/vfov_degrees", 1, 170));
  return key;
}

CameraPath parseCamera(const Validator& V, const json& c) {
  CameraPath cp;
  if (c.is_string()) {
    if (c.get<std::string>() != "scene") V.fail("/camera", "expected \"scene\", a fixed camera object or {\"keys\": [...]}");
    return cp;
  }
  if (!c.is_object()) V.fail("/camera", "expected \"scene\", a fixed camera object or {\"keys\": [...]}");
  if (c.contains("keys")) {
    V.allowOnly(c, "/camera", {"keys"});
    const json& keys = c["keys"];
    if (!keys.is_array() || keys.empty()) V.fail("/camera/keys", "expected a non-empty array of camera keys");
    for (size_t i = 0; i < keys.size(); ++i) {
      const std::string p = "/camera/keys/" + std::to_string(i);
      CameraKey k = parseCameraKey(V, keys[i], p, true);
      if (!cp.keys.empty() && !(k.t > cp.keys.back().t))
        V.fail(p + "/t", "key times must increase strictly");
      cp.keys.push_back(k);
    }
    return cp;
  }
  cp.keys.push_back(parseCameraKey(V, c, "/camera", false));
  return cp;
}

std::vector<double> parseTimes(const Validator& V, const json& t, size_t max_frames) {
  std::vector<double> times;
  if (t.is_array()) {
    if (t.empty()) V.fail("/times", "expected at least one instant");
    if (t.size() > max_frames) V.fail("/times", "more than " + std::to_string(max_frames) + " instants");
    for (size_t i = 0; i < t.size(); ++i) times.push_back(V.number(t[i], "/times/" + std::to_string(i), 0, 1e9));
    std::vector<double> sorted = times;
    std::sort(sorted.begin(), sorted.end());
    for (size_t i = 1; i < sorted.size(); ++i)
      if (sorted[i] == sorted[i - 1]) V.fail("/times", "instant " + std::to_string(sorted[i]) + " s is listed twice");
    return sorted;  // chronological
  }
  if (t.is_number()) return {V.number(t, "/times", 0, 1e9)};
  if (!t.is_object()) V.fail("/times", "expected a list of instants or {\"start\", \"end\", \"step\"}");
  V.allowOnly(t, "/times", {"start", "end", "step"});
  for (const char* k : {"start", "end", "step"})
    if (!t.contains(k)) V.fail(std::string("/times/") + k, "missing");
  const double a = V.number(t["start"], "/times/start", 0, 1e9);
  const double b = V.number(t["end"], "/times/end", 0, 1e9);
  const double s = V.number(t["step"], "/times/step");
  if (b < a) V.fail("/times/end", "end is before start");
  if (!(s > 0)) V.fail("/times/step", "step must be > 0");
  const double n = std::floor((b - a) / s * (1 + 1e-12) + 1e-9) + 1;
  if (n > double(max_frames)) V.fail("/times", "more than " + std::to_string(max_frames) + " instants");
  for (int64_t i = 0; i < int64_t(n); ++i) times.push_back(a + double(i) * s);
  return times;
}

CacheParams parseAccuracy(const Validator& V, const json& a) {
  V.allowOnly(a, "/accuracy", {"rho", "alpha_max_deg", "rmin", "rmax", "record_samples", "a", "chi", "volume_zone"});
  CacheParams p;
  if (a.contains("rho")) p.rho = V.number(a["rho"], "/accuracy/rho", 1e-6, 10);
  if (a.contains("alpha_max_deg")) p.alpha_max_deg = V.number(a["alpha_max_deg"], "/accuracy/alpha_max_deg", 0.1, 90);
  if (a.contains("rmin")) p.rmin = V.number(a["rmin"], "/accuracy/rmin");
  if (a.contains("rmax")) p.rmax = V.number(a["rmax"], "/accuracy/rmax");
  if (p.rmin >= 0 && p.rmax >= 0 && p.rmax < p.rmin) V.fail("/accuracy/rmax", "rmax is smaller than rmin");
  if (a.contains("record_samples"))
    p.record_samples = int(V.integer(a["record_samples"], "/accuracy/record_samples", 1, 1 << 20));
  if (a.contains("a")) p.a = V.number(a["a"], "/accuracy/a", 1e-6, 10);
  if (a.contains("chi")) p.chi = V.number(a["chi"], "/accuracy/chi", 1e-6, 10);
  if (a.contains("volume_zone")) {
    const auto z = a["volume_zone"].is_string() ? parseVolumeZone(a["volume_zone"].get<std::string>()) : std::nullopt;
    if (!z) V.fail("/accuracy/volume_zone", std::string("expected one of ") + kVolumeZoneNames);
    p.volume_zone = *z;
  }
  return p;
}

std::string readText(const std::string& path, const char* what = "the study file") { return readInputFile(path, what); }

StudyVisibility parseVisibility(const Validator& V, const json& v, const std::string& base_dir,
                                const StudyLimits& limits) {
  V.allowOnly(v, "/visibility", {"signs_routes", "rendered", "threshold", "spp", "resolution", "veiling", "frames", "exr"});
  StudyVisibility sv;
  sv.enabled = true;
  if (!v.contains("signs_routes"))
    V.fail("/visibility/signs_routes",
           "missing: a smokevis-signs-routes/1 file (relative to the study file) or that object itself");
  const json& sr = v["signs_routes"];
  if (sr.is_string()) {
    const std::string p = sr.get<std::string>();
    if (p.empty()) V.fail("/visibility/signs_routes", "empty path");
    if (base_dir.empty() && fs::path(p).is_relative())
      V.fail("/visibility/signs_routes", "a relative path needs a study file to resolve against; inline the object");
    sv.signs_routes_file = fs::path(p).is_absolute() ? p : (fs::path(base_dir) / p).lexically_normal().string();
    try {
      sv.signs_routes = json::parse(readText(sv.signs_routes_file, "the signs and routes file"));
    } catch (const json::exception& e) {
      throw InputError(sv.signs_routes_file, "", std::string("not valid JSON: ") + e.what());
    }
  } else if (sr.is_object()) {
    sv.signs_routes = sr;
    sv.signs_routes_file = V.file + " /visibility/signs_routes";
    sv.signs_routes_inline = true;
  } else {
    V.fail("/visibility/signs_routes", "expected a file name or a smokevis-signs-routes/1 object");
  }
  // Validated now: errors name the signs-and-routes file, or the study file and the path inside it.
  try {
    parseSignsRoutes(sv.signs_routes, sv.signs_routes_file);
  } catch (const InputError& e) {
    if (sr.is_string()) throw;
    const std::string what = e.what(), prefix = InputError(e.file(), e.field(), "").what();
    V.fail("/visibility/signs_routes" + e.field(), what.substr(std::min(what.size(), prefix.size())));
  }
  if (v.contains("rendered")) sv.rendered = V.boolean(v["rendered"], "/visibility/rendered");
  if (v.contains("threshold")) sv.threshold = V.number(v["threshold"], "/visibility/threshold", 1e-4, 10);
  if (v.contains("spp")) sv.spp = int(V.integer(v["spp"], "/visibility/spp", 1, limits.max_spp));
  if (v.contains("resolution")) {
    const json& r = v["resolution"];
    if (!r.is_array() || r.size() != 2) V.fail("/visibility/resolution", "expected [width, height] in pixels");
    sv.width = int(V.integer(r[0], "/visibility/resolution/0", 8, limits.max_width));
    sv.height = int(V.integer(r[1], "/visibility/resolution/1", 8, limits.max_height));
  }
  if (v.contains("veiling")) sv.veiling = V.boolean(v["veiling"], "/visibility/veiling");
  if (v.contains("frames")) sv.frames = V.boolean(v["frames"], "/visibility/frames");
  if (v.contains("exr")) sv.exr = V.boolean(v["exr"], "/visibility/exr");
  return sv;
}

}  // namespace

Camera CameraPath::at(double t, const Camera& scene_camera, int width, int height) const {
  Camera c = scene_camera;
  if (width > 0 && height > 0) {
    c.width = width;
    c.height = height;
  }
  if (keys.empty()) return c;
  const CameraKey* a = &keys.front();
  const CameraKey* b = a;
  double u = 0;
  if (t >= keys.back().t) {
    a = b = &keys.back();
  } else if (t > keys.front().t) {
    size_t i = 1;
    while (keys[i].t <= t) ++i;
    a = &keys[i - 1];
    b = &keys[i];
    u = (t - a->t) / (b->t - a->t);
  }
  const float w = float(u);
  auto lerp = [w](const Vec3& p, const Vec3& q) { return p * (1 - w) + q * w; };
  c.position = lerp(a->position, b->position);
  Vec3 fwd = lerp(a->forward, b->forward);
  if (!(length(fwd) > 1e-6f)) fwd = w < 0.5f ? a->forward : b->forward;  // opposite directions
  c.look_at = c.position + normalize(fwd);
  Vec3 up = lerp(a->up, b->up);
  c.up = length(up) > 1e-6f ? normalize(up) : a->up;
  const float va = a->vfov_degrees < 0 ? scene_camera.vfov_degrees : a->vfov_degrees;
  const float vb = b->vfov_degrees < 0 ? scene_camera.vfov_degrees : b->vfov_degrees;
  c.vfov_degrees = va * (1 - w) + vb * w;
  return c;
}

Study parseStudy(const json& j, const std::string& file, const std::string& base_dir, const StudyLimits& limits) {
  const Validator V{file};
  if (!j.is_object()) V.fail("", "a study is a JSON object");
  V.allowOnly(j, "", {"format", "name", "description", "scene", "camera", "times", "method", "accuracy", "spp",
                      "edge_spp", "seed", "resolution", "outputs", "visibility"});
  if (!j.contains("format")) V.fail("/format", std::string("missing; expected \"") + kStudyFormat + "\"");
  if (V.string(j["format"], "/format") != kStudyFormat)
    V.fail("/format", std::string("unsupported format; this build reads \"") + kStudyFormat + "\"");
  Study s;
  s.file = file;
  s.base_dir = base_dir;
  if (j.contains("name")) s.name = V.string(j["name"], "/name");
  if (j.contains("description")) V.string(j["description"], "/description");

  if (!j.contains("scene")) V.fail("/scene", "missing: a scene JSON path or {\"id\": \"<held scene id>\"}");
  const json& sc = j["scene"];
  if (sc.is_string() || (sc.is_object() && sc.contains("path"))) {
    std::string p;
    if (sc.is_string()) {
      p = sc.get<std::string>();
    } else {
      V.allowOnly(sc, "/scene", {"path"});
      p = V.string(sc["path"], "/scene/path");
    }
    if (p.empty()) V.fail("/scene", "empty scene path");
    if (base_dir.empty() && fs::path(p).is_relative())
      V.fail("/scene", "a relative scene path needs a study file to resolve against; name a held scene with {\"id\": ...}");
    s.scene.path = fs::path(p).is_absolute() ? p : (fs::path(base_dir) / p).lexically_normal().string();
  } else if (sc.is_object() && sc.contains("id")) {
    V.allowOnly(sc, "/scene", {"id"});
    s.scene.id = V.string(sc["id"], "/scene/id");
    if (s.scene.id.empty()) V.fail("/scene/id", "empty scene id");
  } else {
    V.fail("/scene", "expected a scene JSON path or {\"id\": \"<held scene id>\"}");
  }
  if (s.name.empty())
    s.name = s.scene.path.empty() ? s.scene.id : fs::path(s.scene.path).parent_path().filename().string();

  if (j.contains("camera")) s.camera = parseCamera(V, j["camera"]);
  if (!j.contains("times")) V.fail("/times", "missing: the instants to render, e.g. [0, 30, 60] or {\"start\": 0, \"end\": 60, \"step\": 10}");
  s.times = parseTimes(V, j["times"], limits.max_frames);

  if (j.contains("method")) {
    s.method = V.string(j["method"], "/method");
    if (s.method.empty()) V.fail("/method", "empty method name");  // checked against the build by checkMethod()
  }
  if (j.contains("accuracy")) s.params = parseAccuracy(V, j["accuracy"]);
  if (j.contains("spp")) s.spp = int(V.integer(j["spp"], "/spp", 1, limits.max_spp));
  if (j.contains("edge_spp")) s.edge_spp = int(V.integer(j["edge_spp"], "/edge_spp", 0, limits.max_spp));
  if (j.contains("seed")) s.seed = uint64_t(V.integer(j["seed"], "/seed", 0, (int64_t(1) << 53)));
  if (j.contains("resolution")) {
    const json& r = j["resolution"];
    if (!r.is_array() || r.size() != 2) V.fail("/resolution", "expected [width, height] in pixels");
    s.width = int(V.integer(r[0], "/resolution/0", 1, limits.max_width));
    s.height = int(V.integer(r[1], "/resolution/1", 1, limits.max_height));
  }
  if (j.contains("outputs")) {
    const json& o = j["outputs"];
    V.allowOnly(o, "/outputs", {"exr", "luminance", "png", "png_exposure", "stats", "sensors", "metrics"});
    if (o.contains("exr")) s.outputs.exr = V.boolean(o["exr"], "/outputs/exr");
    if (o.contains("luminance")) s.outputs.luminance = V.boolean(o["luminance"], "/outputs/luminance");
    if (o.contains("png")) s.outputs.png = V.boolean(o["png"], "/outputs/png");
    if (o.contains("stats")) s.outputs.stats = V.boolean(o["stats"], "/outputs/stats");
    if (o.contains("png_exposure") && !o["png_exposure"].is_null())
      s.outputs.png_exposure = V.number(o["png_exposure"], "/outputs/png_exposure", -40, 40);
    for (const char* later : {"sensors", "metrics"})
      if (o.contains(later)) V.fail(std::string("/outputs/") + later, "not supported by this build yet");
    if (!s.outputs.exr && !s.outputs.luminance && !s.outputs.png)
      V.fail("/outputs", "every image output is switched off; enable at least one of exr, luminance, png");
  }
  if (j.contains("visibility")) s.visibility = parseVisibility(V, j["visibility"], base_dir, limits);
  return s;
}

Study parseStudyText(const std::string& text, const std::string& file, const std::string& base_dir,
                     const StudyLimits& limits) {
  json j;
  try {
    j = parseJsonRejectingDuplicates(text, file);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for 1e999
    // e.byte locates the error; NaN/Infinity are not JSON and land here too.
    std::string what = e.what();
    const auto pos = what.find("parse error");
    throw InputError(file, "", "not valid JSON (" + (pos == std::string::npos ? what : what.substr(pos)) +
                                   "); note that NaN and Infinity are not JSON numbers");
  }
  return parseStudy(j, file, base_dir, limits);
}

Study loadStudy(const std::string& path, const StudyLimits& limits) {
  const std::string dir = fs::absolute(path).parent_path().string();
  return parseStudyText(readText(path), path, dir, limits);
}

json studyToJson(const Study& s) {
  json j;
  j["format"] = kStudyFormat;
  j["name"] = s.name;
  if (!s.scene.id.empty())
    j["scene"] = {{"id", s.scene.id}};
  else
    j["scene"] = {{"path", s.scene.path}};
  if (!s.camera.keys.empty()) {
    auto key = [](const CameraKey& k) {
      json o = {{"position", {k.position.x, k.position.y, k.position.z}},
                {"direction", {k.forward.x, k.forward.y, k.forward.z}},
                {"up", {k.up.x, k.up.y, k.up.z}}};
      if (k.vfov_degrees > 0) o["vfov_degrees"] = k.vfov_degrees;
      return o;
    };
    if (s.camera.keys.size() == 1) {
      j["camera"] = key(s.camera.keys[0]);
    } else {
      json keys = json::array();
      for (const auto& k : s.camera.keys) {
        json o = key(k);
        o["t"] = k.t;
        keys.push_back(o);
      }
      j["camera"] = {{"keys", keys}};
    }
  }
  j["times"] = s.times;
  j["method"] = s.method;
  j["accuracy"] = {{"rho", s.params.rho}, {"alpha_max_deg", s.params.alpha_max_deg}, {"rmin", s.params.rmin},
                   {"rmax", s.params.rmax}, {"record_samples", s.params.record_samples}, {"a", s.params.a},
                   {"chi", s.params.chi}, {"volume_zone", volumeZoneName(s.params.volume_zone)}};
  j["spp"] = s.spp;
  if (s.edge_spp >= 0) j["edge_spp"] = s.edge_spp;
  j["seed"] = s.seed;
  if (s.width > 0) j["resolution"] = {s.width, s.height};
  j["outputs"] = {{"exr", s.outputs.exr}, {"luminance", s.outputs.luminance}, {"png", s.outputs.png},
                  {"stats", s.outputs.stats}};
  if (std::isfinite(s.outputs.png_exposure)) j["outputs"]["png_exposure"] = s.outputs.png_exposure;
  if (s.visibility.enabled) {
    const StudyVisibility& v = s.visibility;
    j["visibility"] = {{"signs_routes", v.signs_routes}, {"rendered", v.rendered}, {"threshold", v.threshold},
                       {"resolution", {v.width, v.height}}, {"veiling", v.veiling}, {"frames", v.frames},
                       {"exr", v.exr}};
    if (v.spp > 0) j["visibility"]["spp"] = v.spp;
  }
  return j;
}

std::string frameStem(int index, double time) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "frame_%04d_t%07.3f", index, time);
  return buf;
}

}  // namespace smokevis
