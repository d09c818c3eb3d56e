// smokevisd: the daemon. Holds scenes and their caches, runs studies from a durable queue, serves
// smokevis.v1 over gRPC (docs/api.md, docs/operations.md).
//
//   smokevisd --listen 127.0.0.1:50051 --data-dir DIR [--config FILE] [--max-concurrent-jobs N]
//             [--tls-cert PEM --tls-key PEM] [--token-file F | env SMOKEVIS_TOKEN] [--scene-root DIR]
//
// Binds loopback by default; any other address needs TLS and a token. SIGTERM/SIGINT drain: no
// new job starts, running jobs get drain_seconds, then are checkpointed (they resume on restart).
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "core/error.h"
#include "core/input_file.h"
#include "server/config.h"
#include "core/input_check.h"
#include "server/job_manager.h"
#include "server/journal.h"
#include "server/scene_registry.h"
#include "server/services.h"
#include "server/util.h"
#include "study/study_runner.h"

namespace fs = std::filesystem;
using namespace smokevis::server;

namespace {

std::string readFile(const std::string& path, const char* what) {
  return smokevis::readInputFile(path, std::string("the ") + what + " file");
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}

void setupLogging(const std::string& level) {
  auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  for (const char* name : {"smokevisd", "jobs", "scenes", "cache", "study"}) {
    auto l = std::make_shared<spdlog::logger>(name, sink);
    spdlog::register_logger(l);
  }
  spdlog::set_default_logger(spdlog::get("smokevisd"));
  spdlog::set_level(spdlog::level::from_str(level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ [%n] %v");
}

// Holds an exclusive flock on DATA/smokevisd.lock for the daemon's lifetime (the kernel drops it
// when the process ends, also on kill -9); the file holds the holder's pid for the message.
class DataDirLock {
 public:
  explicit DataDirLock(const std::string& data_dir) {
    const std::string path = (fs::path(data_dir) / "smokevisd.lock").string();
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw std::runtime_error("cannot open " + path + ": " + std::strerror(errno));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      char buf[32] = {0};
      const ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
      const std::string pid = trim(n > 0 ? std::string(buf, size_t(n)) : std::string());
      ::close(fd_);
      if (err != EWOULDBLOCK) throw std::runtime_error("cannot lock " + path + ": " + std::strerror(err));
      throw std::runtime_error("the data directory " + data_dir + " is in use by another smokevisd" +
                               (pid.empty() ? std::string() : " (pid " + pid + ")") +
                               "; stop it first, or give this one another --data-dir");
    }
    const std::string pid = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) != ssize_t(pid.size()))
      throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  }
  ~DataDirLock() { ::close(fd_); }
  DataDirLock(const DataDirLock&) = delete;
  DataDirLock& operator=(const DataDirLock&) = delete;

 private:
  int fd_ = -1;
};

int run(int argc, char** argv) {
  ServerConfig cfg;
  std::string config_file, token_file;
  std::string listen_opt, data_opt, cert_opt, key_opt, root_opt, level_opt;
  int jobs_opt = 0;
  CLI::App app{"smokevisd — the smokevis daemon (gRPC service, job queue, caches)"};
  app.add_option("--listen", listen_opt, "address to bind (default 127.0.0.1:50051; port 0 = any free port)");
  app.add_option("--data-dir", data_opt, "journal, results, scenes and snapshots (required)");
  app.add_option("--config", config_file, "JSON config file (docs/operations.md)");
  app.add_option("--max-concurrent-jobs", jobs_opt, "jobs running at once (default 1)")->check(CLI::Range(1, 256));
  app.add_option("--tls-cert", cert_opt, "PEM server certificate (required with --tls-key for non-loopback)");
  app.add_option("--tls-key", key_opt, "PEM private key");
  app.add_option("--token-file", token_file, "file holding the bearer token clients must send (or env SMOKEVIS_TOKEN)");
  app.add_option("--scene-root", root_opt, "directory inside which LoadScenePath / keyframe server paths resolve");
  app.add_option("--log-level", level_opt, "trace, debug, info, warn, error, critical, off")
      ->check(CLI::IsMember(kLogLevels));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (!config_file.empty()) loadConfigFile(config_file, cfg);
  if (!listen_opt.empty()) cfg.listen = listen_opt;
  if (!data_opt.empty()) cfg.data_dir = data_opt;
  if (jobs_opt > 0) cfg.max_concurrent_jobs = jobs_opt;
  if (!cert_opt.empty()) cfg.tls_cert = cert_opt;
  if (!key_opt.empty()) cfg.tls_key = key_opt;
  if (!root_opt.empty()) cfg.scene_root = root_opt;
  if (!level_opt.empty()) cfg.log_level = level_opt;
  if (!token_file.empty()) cfg.token = trim(readFile(token_file, "--token-file"));
  else if (const char* t = std::getenv("SMOKEVIS_TOKEN"); t && *t && cfg.token.empty()) cfg.token = trim(t);
  if (cfg.data_dir.empty()) {
    std::cerr << "smokevisd: --data-dir DIR is required\n";
    return 2;
  }
  if (const std::string err = listenAddressError(cfg.listen); !err.empty()) {
    std::cerr << "smokevisd: " << err << "\n";
    return 2;
  }
  setupLogging(cfg.log_level);
  auto log = spdlog::get("smokevisd");

  const bool tls = !cfg.tls_cert.empty() || !cfg.tls_key.empty();
  if (tls && (cfg.tls_cert.empty() || cfg.tls_key.empty())) {
    std::cerr << "smokevisd: --tls-cert and --tls-key go together\n";
    return 2;
  }
  if (!isLoopbackAddress(cfg.listen) && (!tls || cfg.token.empty())) {
    std::cerr << "smokevisd: refusing to bind " << cfg.listen
              << " without TLS and a token: give --tls-cert, --tls-key and --token-file (or SMOKEVIS_TOKEN), "
                 "or bind 127.0.0.1 and use an SSH tunnel\n";
    return 2;
  }

  // Signals go to one thread (sigwait), blocked everywhere else (set before any thread starts).
  sigset_t sigs;
  sigemptyset(&sigs);
  sigaddset(&sigs, SIGTERM);
  sigaddset(&sigs, SIGINT);
  pthread_sigmask(SIG_BLOCK, &sigs, nullptr);
  signal(SIGPIPE, SIG_IGN);

  fs::create_directories(cfg.data_dir);
  // One daemon per data directory: a second one would empty staging/ under the first one's
  // uploads, run its queued jobs again and remove its listen_address.
  const DataDirLock data_lock(cfg.data_dir);
  for (const char* d : {"jobs", "scenes", "snapshots", "staging"}) fs::create_directories(fs::path(cfg.data_dir) / d);
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(fs::path(cfg.data_dir) / "staging")) fs::remove_all(e.path(), ec);

  Journal journal((fs::path(cfg.data_dir) / "journal.sqlite").string());
  SceneRegistry scenes(journal, cfg);
  scenes.restore();
  JobManager jobs(journal, scenes, cfg);
  Daemon daemon{cfg, journal, scenes, jobs};
  SceneServiceImpl scene_service(daemon);
  JobServiceImpl job_service(daemon);
  CacheServiceImpl cache_service(daemon);

  grpc::EnableDefaultHealthCheckService(true);
#ifdef SMOKEVIS_HAVE_GRPC_REFLECTION
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
#endif
  grpc::ServerBuilder builder;
  std::shared_ptr<grpc::ServerCredentials> creds;
  if (tls) {
    grpc::SslServerCredentialsOptions opts;
    opts.pem_key_cert_pairs.push_back({readFile(cfg.tls_key, "--tls-key"), readFile(cfg.tls_cert, "--tls-cert")});
    creds = grpc::SslServerCredentials(opts);
  } else {
    creds = grpc::InsecureServerCredentials();
  }
  int port = 0;
  builder.AddListeningPort(cfg.listen, creds, &port);
  // gRPC sets SO_REUSEPORT by default: a second daemon on a port in use would bind it too and
  // share its connections. Without it, the bind fails and the daemon says so.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.SetMaxReceiveMessageSize(cfg.limits.max_message_bytes);
  builder.SetMaxSendMessageSize(cfg.limits.max_message_bytes);
  builder.RegisterService(&scene_service);
  builder.RegisterService(&job_service);
  builder.RegisterService(&cache_service);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || (port == 0 && cfg.listen.rfind("unix:", 0) != 0)) {
    log->critical("cannot listen on {}: the address is in use (another smokevisd?) or not an address of this "
                  "machine; pick another --listen port, or 127.0.0.1:0 for any free one",
                  cfg.listen);
    return 1;
  }
  std::string bound = cfg.listen;
  if (bound.rfind("unix:", 0) != 0) bound = bound.substr(0, bound.rfind(':')) + ":" + std::to_string(port);
  auto* health = server->GetHealthCheckService();
  health->SetServingStatus(true);
  jobs.start();
  smokevis::writeTextAtomically((fs::path(cfg.data_dir) / "listen_address").string(), bound + "\n");
  log->info("smokevisd listening on {} ({}{}), data in {}, {} concurrent job(s), {} scene(s) held", bound,
            tls ? "TLS" : "plaintext, loopback only", cfg.token.empty() ? "" : ", bearer token required",
            cfg.data_dir, cfg.max_concurrent_jobs, scenes.size());

  int sig = 0;
  sigwait(&sigs, &sig);
  log->info("received {}; draining (up to {:.0f} s), then checkpointing unfinished jobs", strsignal(sig),
            cfg.drain_seconds);
  health->SetServingStatus(false);
  jobs.shutdown(cfg.drain_seconds);
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  fs::remove(fs::path(cfg.data_dir) / "listen_address", ec);
  log->info("smokevisd stopped");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // The child that reads an untrusted file first (core/input_check.h).
  if (argc >= 2 && std::strcmp(argv[1], "--check-input") == 0) return smokevis::runInputCheck(argc, argv);
  smokevis::setInputCheckExecutable("/proc/self/exe", "smokevisd");
  try {
    return run(argc, argv);
  } catch (const smokevis::InputError& e) {
    std::cerr << "smokevisd: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "smokevisd: fatal: " << e.what() << "\n";
    return 1;
  }
}
