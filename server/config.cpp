#include "server/config.h"

#include <algorithm>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/error.h"

namespace smokevis::server {
using nlohmann::json;

void loadConfigFile(const std::string& path, ServerConfig& c) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot open the config file");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw InputError(path, "", std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object()) throw InputError(path, "/", "expected an object");
  auto str = [&](const json& o, const char* k, std::string& v, const std::string& p) {
    if (!o.contains(k)) return;
    if (!o[k].is_string()) throw InputError(path, p + "/" + k, "expected a string");
    v = o[k].get<std::string>();
  };
  auto num = [&](const json& o, const char* k, auto& v, const std::string& p, double lo, double hi) {
    if (!o.contains(k)) return;
    if (!o[k].is_number() || o[k].get<double>() < lo || o[k].get<double>() > hi)
      throw InputError(path, p + "/" + k, "expected a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    v = static_cast<std::remove_reference_t<decltype(v)>>(o[k].get<double>());
  };
  for (auto it = j.begin(); it != j.end(); ++it) {
    static const char* known[] = {"listen", "data_dir", "scene_root", "max_concurrent_jobs", "threads_per_job",
                                  "drain_seconds", "tls_cert", "tls_key", "token_file", "log_level", "limits"};
    bool ok = false;
    for (const char* k : known) ok = ok || it.key() == k;
    if (!ok) throw InputError(path, "/" + it.key(), "unknown field");
  }
  str(j, "listen", c.listen, "");
  str(j, "data_dir", c.data_dir, "");
  str(j, "scene_root", c.scene_root, "");
  num(j, "max_concurrent_jobs", c.max_concurrent_jobs, "", 1, 256);
  num(j, "threads_per_job", c.threads_per_job, "", 0, 4096);
  num(j, "drain_seconds", c.drain_seconds, "", 0, 86400);
  str(j, "tls_cert", c.tls_cert, "");
  str(j, "tls_key", c.tls_key, "");
  str(j, "log_level", c.log_level, "");
  if (std::find(kLogLevels.begin(), kLogLevels.end(), c.log_level) == kLogLevels.end()) {
    std::string levels;
    for (const std::string& l : kLogLevels) levels += (levels.empty() ? "" : ", ") + l;
    throw InputError(path, "/log_level", "expected one of " + levels);
  }
  if (j.contains("listen"))
    if (const std::string err = listenAddressError(c.listen); !err.empty()) throw InputError(path, "/listen", err);
  if (j.contains("token_file")) {
    std::string f;
    str(j, "token_file", f, "");
    std::ifstream t(f);
    if (!t) throw InputError(path, "/token_file", "cannot read " + f);
    std::getline(t, c.token);
  }
  if (j.contains("limits")) {
    const json& l = j["limits"];
    if (!l.is_object()) throw InputError(path, "/limits", "expected an object");
    Limits& L = c.limits;
    for (auto it = l.begin(); it != l.end(); ++it) {
      static const char* known[] = {"max_scene_bytes", "max_scene_files", "max_triangles", "max_keyframe_bytes",
                                    "max_width", "max_height", "max_pixels", "max_spp", "max_frames",
                                    "max_queued_jobs", "max_scenes", "max_message_bytes", "stream_chunk_bytes"};
      bool ok = false;
      for (const char* k : known) ok = ok || it.key() == k;
      if (!ok) throw InputError(path, "/limits/" + it.key(), "unknown limit");
    }
    num(l, "max_scene_bytes", L.max_scene_bytes, "/limits", 1, 1e13);
    num(l, "max_scene_files", L.max_scene_files, "/limits", 1, 1e6);
    num(l, "max_triangles", L.max_triangles, "/limits", 1, 1e10);
    num(l, "max_keyframe_bytes", L.max_keyframe_bytes, "/limits", 1, 1e13);
    num(l, "max_width", L.max_width, "/limits", 1, 65536);
    num(l, "max_height", L.max_height, "/limits", 1, 65536);
    // 2^26, the scene loader's limit: pixel ids are 32-bit (core/scene_loader.cpp).
    num(l, "max_pixels", L.max_pixels, "/limits", 1, double(1 << 26));
    num(l, "max_spp", L.max_spp, "/limits", 1, 1 << 24);
    num(l, "max_frames", L.max_frames, "/limits", 1, 1e7);
    num(l, "max_queued_jobs", L.max_queued_jobs, "/limits", 1, 1e7);
    num(l, "max_scenes", L.max_scenes, "/limits", 1, 1e5);
    num(l, "max_message_bytes", L.max_message_bytes, "/limits", 65536, 1 << 30);
    num(l, "stream_chunk_bytes", L.stream_chunk_bytes, "/limits", 1024, 1 << 20);
  }
}

std::string listenAddressError(const std::string& listen) {
  if (listen.rfind("unix:", 0) == 0) return "";
  const auto colon = listen.rfind(':');
  const std::string host = colon == std::string::npos ? "" : listen.substr(0, colon);
  const std::string port = colon == std::string::npos ? "" : listen.substr(colon + 1);
  const std::string want = "; expected HOST:PORT with PORT in 0..65535 (0 = any free port), e.g. 127.0.0.1:50051";
  if (colon == std::string::npos) return "listen address '" + listen + "' has no port" + want;
  if (host.empty() || (host[0] == '[' && host.back() != ']')) return "listen address '" + listen + "' has no host" + want;
  if (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos ||
      std::stoi(port) > 65535)
    return "listen address '" + listen + "' has no valid port" + want;
  return "";
}

bool isLoopbackAddress(const std::string& listen) {
  if (listen.rfind("unix:", 0) == 0) return true;
  std::string host = listen;
  if (!host.empty() && host[0] == '[') {
    host = host.substr(1, host.find(']') - 1);
    return host == "::1";
  }
  const auto colon = host.rfind(':');
  if (colon != std::string::npos) host = host.substr(0, colon);
  if (host == "localhost") return true;
  return host.rfind("127.", 0) == 0;
}

}  // namespace smokevis::server
