#pragma once
// Test harness: a real smokevisd on 127.0.0.1 (port 0: the daemon picks a free one and writes it to
// DATA/listen_address), the real smokevis client run as a process, and gRPC stubs.
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/grpcpp.h>
#include <nlohmann/json.hpp>
#include <gtest/gtest.h>

#include "core/film.h"

#include "smokevis/v1/cache.grpc.pb.h"
#include "smokevis/v1/jobs.grpc.pb.h"
#include "smokevis/v1/scenes.grpc.pb.h"

namespace smokevis::test {
namespace fs = std::filesystem;

inline std::string binDir() { return SMOKEVIS_BIN_DIR; }
inline std::string sourceDir() { return SMOKEVIS_SOURCE_DIR; }

inline std::string readFileText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& tag) {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path = fs::temp_directory_path() /
           ("smokevis_it_" + tag + "_" + (info ? std::string(info->name()) : "x") + "_" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    if (!::testing::Test::HasFailure()) fs::remove_all(path, ec);
  }
};

struct ProcResult {
  int rc = -1;
  std::string out, err;
};

// Runs build/bin/<prog> args..., env additions, waits; returns exit code and output. With
// `timeout_seconds` > 0 a program still running then is stopped (SIGTERM) and rc is -1 (for
// programs that must refuse to start, such as a second smokevisd).
inline ProcResult runProgram(const std::string& prog, const std::vector<std::string>& args,
                             const std::map<std::string, std::string>& env = {}, const fs::path& cwd = {},
                             int timeout_seconds = 0) {
  static int counter = 0;
  const fs::path tmp = fs::temp_directory_path() / ("smokevis_proc_" + std::to_string(::getpid()) + "_" +
                                                    std::to_string(__atomic_fetch_add(&counter, 1, __ATOMIC_SEQ_CST)));
  const std::string out = tmp.string() + ".out", err = tmp.string() + ".err";
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (!cwd.empty() && ::chdir(cwd.c_str()) != 0) _exit(127);
    FILE* o = std::freopen(out.c_str(), "w", stdout);
    FILE* e = std::freopen(err.c_str(), "w", stderr);
    (void)o;
    (void)e;
    for (const auto& [k, v] : env) ::setenv(k.c_str(), v.c_str(), 1);
    std::vector<std::string> full{binDir() + "/" + prog};
    full.insert(full.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& s : full) argv.push_back(s.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  bool timed_out = false;
  if (timeout_seconds > 0) {
    int polls = timeout_seconds * 100;
    while (::waitpid(pid, &status, WNOHANG) != pid) {
      if (--polls < 0) {
        timed_out = true;
        ::kill(pid, SIGTERM);
        ::waitpid(pid, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  } else {
    ::waitpid(pid, &status, 0);
  }
  ProcResult r;
  r.rc = timed_out ? -1 : WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = readFileText(out);
  r.err = readFileText(err);
  fs::remove(out);
  fs::remove(err);
  return r;
}

// The job's status from the daemon (GetJob), expecting the call to succeed.
inline smokevis::v1::JobStatus getJob(const std::shared_ptr<grpc::Channel>& ch, const std::string& id) {
  auto stub = smokevis::v1::JobService::NewStub(ch);
  grpc::ClientContext ctx;
  smokevis::v1::GetJobRequest req;
  req.set_job_id(id);
  smokevis::v1::JobStatus s;
  EXPECT_TRUE(stub->GetJob(&ctx, req, &s).ok());
  return s;
}

inline ProcResult runClient(const std::vector<std::string>& args, const std::map<std::string, std::string>& env = {}) {
  return runProgram("smokevis", args, env);
}

inline std::string lastLine(const std::string& s) {
  std::string t = s;
  while (!t.empty() && t.back() == '\n') t.pop_back();
  const auto p = t.rfind('\n');
  return p == std::string::npos ? t : t.substr(p + 1);
}

class Daemon {
 public:
  explicit Daemon(fs::path data_dir, std::vector<std::string> extra = {}, std::map<std::string, std::string> env = {})
      : data_(std::move(data_dir)), extra_(std::move(extra)), env_(std::move(env)) {}
  ~Daemon() {
    if (pid_ > 0) kill9();
  }

  void start() {
    fs::create_directories(data_);
    fs::remove(data_ / "listen_address");
    log_ = data_ / ("smokevisd." + std::to_string(starts_++) + ".log");
    pid_ = ::fork();
    if (pid_ == 0) {
      FILE* o = std::freopen(log_.c_str(), "w", stdout);
      FILE* e = std::freopen(log_.c_str(), "a", stderr);
      (void)o;
      (void)e;
      for (const auto& [k, v] : env_) ::setenv(k.c_str(), v.c_str(), 1);
      std::vector<std::string> full{binDir() + "/smokevisd", "--listen", "127.0.0.1:0", "--data-dir", data_.string()};
      full.insert(full.end(), extra_.begin(), extra_.end());
      std::vector<char*> argv;
      for (auto& s : full) argv.push_back(s.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      _exit(127);
    }
    // Ready when it has written its address (after the server started); bounded by a poll count,
    // not by a clock, so a slow machine only waits longer.
    for (int i = 0; i < 3000; ++i) {
      if (fs::exists(data_ / "listen_address")) {
        address_ = readFileText(data_ / "listen_address");
        while (!address_.empty() && address_.back() == '\n') address_.pop_back();
        if (!address_.empty()) return;
      }
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        FAIL() << "smokevisd exited at start:\n" << readFileText(log_);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    FAIL() << "smokevisd did not come up:\n" << readFileText(log_);
  }
  void kill9() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  int terminate() {  // SIGTERM, returns the exit code
    if (pid_ <= 0) return -1;
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  bool alive() const { return pid_ > 0 && ::kill(pid_, 0) == 0; }
  const std::string& address() const { return address_; }
  const fs::path& dataDir() const { return data_; }
  std::string log() const { return readFileText(log_); }

  std::shared_ptr<grpc::Channel> channel() const {
    return grpc::CreateChannel(address_, grpc::InsecureChannelCredentials());
  }

 private:
  fs::path data_, log_;
  std::vector<std::string> extra_;
  std::map<std::string, std::string> env_;
  pid_t pid_ = -1;
  int starts_ = 0;
  std::string address_;
};

// A tiny study of the bundled Cornell box (absolute scene path), written to dir/study.json.
inline fs::path writeStudy(const fs::path& dir, int frames, int res, int spp, const std::string& extra_json = "") {
  fs::create_directories(dir);
  std::ostringstream times;
  for (int i = 0; i < frames; ++i) times << (i ? ", " : "") << i * 0.5;
  const fs::path p = dir / "study.json";
  std::ofstream(p) << R"({"format": "smokevis-study/1", "name": "it", "scene": ")"
                   << (fs::path(sourceDir()) / "scenes/cornell-box/scene.json").string() << R"(", "times": [)"
                   << times.str() << R"(], "resolution": [)" << res << ", " << res << R"(], "spp": )" << spp
                   << R"(, "seed": 7)" << extra_json << "}";
  return p;
}

inline std::vector<std::string> sortedFiles(const fs::path& dir) {
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file()) v.push_back(e.path().filename().string());
  std::sort(v.begin(), v.end());
  return v;
}

// Every spectral EXR (not the _luminance ones) of a is pixel-identical to the one of the same name in b.
inline void expectSameImages(const fs::path& a, const fs::path& b) {
  for (const auto& name : sortedFiles(a)) {
    if (name.size() < 4 || name.substr(name.size() - 4) != ".exr" || name.find("_luminance") != std::string::npos)
      continue;
    const smokevis::Image x = smokevis::readSpectralExr((a / name).string());
    const smokevis::Image y = smokevis::readSpectralExr((b / name).string());
    ASSERT_EQ(x.width, y.width) << name;
    ASSERT_EQ(x.height, y.height) << name;
    for (size_t i = 0; i < x.pixels.size(); ++i) ASSERT_TRUE(x.pixels[i] == y.pixels[i]) << name << " pixel " << i;
  }
}

// A copy of scenes/smoke-corridor in `dir` whose medium lists only the keyframes at 0 and 60 s
// (the tests add the 120 s one over gRPC); returns its scene.json.
inline fs::path twoKeyframeCorridor(const fs::path& dir) {
  const fs::path src = fs::path(sourceDir()) / "scenes/smoke-corridor";
  fs::create_directories(dir);
  auto scene = nlohmann::json::parse(readFileText(src / "scene.json"));
  auto& kfs = scene["media"][0]["keyframes"];
  EXPECT_EQ(kfs.size(), 3u);
  EXPECT_EQ(kfs[2]["time"].get<double>(), 120.0);
  kfs.erase(2);
  std::ofstream(dir / "scene.json") << scene.dump(1);
  for (const char* f : {"smoke_0.vdb", "smoke_1.vdb"}) fs::copy_file(src / f, dir / f);
  return dir / "scene.json";
}

}  // namespace smokevis::test
