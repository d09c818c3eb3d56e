#pragma once
// smokevisd configuration: command line over an optional JSON config file (--config) over
// defaults. Limits protect the daemon from client input; docs/operations.md lists them.
#include <cstdint>
#include <string>
#include <vector>

namespace smokevis::server {

struct Limits {
  uint64_t max_scene_bytes = 256ull << 20;     // all files of one scene upload
  uint32_t max_scene_files = 1000;
  uint64_t max_triangles = 20'000'000;
  uint64_t max_keyframe_bytes = 2ull << 30;    // one .vdb upload
  int max_width = 8192, max_height = 8192;
  uint64_t max_pixels = 16'777'216;            // width * height of one frame (at most 2^26)
  int max_spp = 65536;
  uint32_t max_frames = 10000;                 // instants of one study
  uint32_t max_queued_jobs = 1000;             // queued + running
  uint32_t max_scenes = 64;
  int max_message_bytes = 4 << 20;             // gRPC receive limit (chunks of uploads)
  int stream_chunk_bytes = 64 << 10;           // frame file chunks sent by WatchJob
};

struct ServerConfig {
  std::string listen = "127.0.0.1:50051";
  std::string data_dir;
  std::string scene_root;        // LoadScenePath / keyframe server paths resolve inside it; "" = disabled
  int max_concurrent_jobs = 1;
  int threads_per_job = 0;       // 0 = all cores (TBB)
  double drain_seconds = 30;     // SIGTERM: wait this long for running jobs, then checkpoint them
  std::string tls_cert, tls_key;
  std::string token;             // bearer token ("" = none; required for non-loopback binds)
  std::string log_level = "info";
  Limits limits;
};

// Applies a JSON config file's fields onto `config` (unknown fields are an error naming them).
void loadConfigFile(const std::string& path, ServerConfig& config);

// The spdlog levels --log-level and "log_level" accept.
inline const std::vector<std::string> kLogLevels{"trace", "debug", "info", "warn", "error", "critical", "off"};

// "" when `listen` is HOST:PORT with PORT in 0..65535 (or a unix: socket); otherwise what is wrong.
std::string listenAddressError(const std::string& listen);

// True for 127.0.0.0/8, [::1], localhost and unix: sockets.
bool isLoopbackAddress(const std::string& listen);

}  // namespace smokevis::server
