#include "core/input_check.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "core/error.h"
#include "core/media.h"
#include "core/scene_loader.h"

extern char** environ;

namespace smokevis {
namespace {

namespace fs = std::filesystem;

std::string& checkExecutable() {
  static std::string path;
  return path;
}
std::string& checkProgram() {
  static std::string name = "smokevisd";
  return name;
}

bool& inChild() {
  static bool child = false;
  return child;
}

// The child marks on stderr each file it starts and ends reading (ReadingInputFile) with lines
// that begin with this byte; what is left of stderr is the child's report.
constexpr char kMark = '\x1e';

// A path in a mark, one line whatever it holds: '%', line breaks and the mark byte as %XX.
std::string escapeMarkPath(const std::string& p) {
  std::string e;
  for (const char c : p) {
    if (c == '%' || c == '\n' || c == '\r' || c == kMark) {
      char hex[4];
      std::snprintf(hex, sizeof hex, "%%%02X", unsigned(static_cast<unsigned char>(c)));
      e += hex;
    } else {
      e += c;
    }
  }
  return e;
}

std::string unescapeMarkPath(const std::string& e) {
  std::string p;
  for (size_t i = 0; i < e.size(); ++i) {
    if (e[i] == '%' && i + 2 < e.size() && std::isxdigit(static_cast<unsigned char>(e[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(e[i + 2]))) {
      p += char(std::stoi(e.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      p += e[i];
    }
  }
  return p;
}

// Removes the marks from the child's stderr; returns the file it was reading when it stopped
// ("" when it was inside none).
std::string unfinishedRead(std::string* out) {
  std::istringstream in(*out);
  std::string line, rest;
  std::vector<std::string> stack;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == kMark) {
      if (line.compare(1, 8, "reading ") == 0) stack.push_back(unescapeMarkPath(line.substr(9)));
      else if (!stack.empty()) stack.pop_back();
      continue;
    }
    rest += line;
    if (!in.eof()) rest += '\n';
  }
  *out = rest;
  return stack.empty() ? "" : stack.back();
}

void runChild(const std::vector<std::string>& args, std::string file) {
  if (checkExecutable().empty()) return;
  // The child's stderr goes to a temporary file (no pipe to drain while waiting).
  const fs::path err = fs::temp_directory_path() / (checkProgram() + "_check_" + std::to_string(::getpid()) + "_" +
                                                     std::to_string(std::hash<std::thread::id>{}(std::this_thread::get_id())));
  std::vector<std::string> a = {checkProgram(), "--check-input"};
  a.insert(a.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& s : a) argv.push_back(s.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, checkExecutable().c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error(std::string("cannot start the input check process: ") + std::strerror(rc));
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(kInputCheckSeconds);
  bool timed_out = false;
  for (;;) {
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (w < 0 && errno != EINTR) throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      timed_out = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::string out;
  {
    std::ifstream in(err);
    std::stringstream ss;
    ss << in.rdbuf();
    out = ss.str();
  }
  std::error_code ec;
  fs::remove(err, ec);
  const std::string reading = unfinishedRead(&out);
  // The file the child was inside when it stopped. A heap corrupted by one file can be noticed
  // while the next one is read, so a scene's message says that an earlier file may be the cause.
  std::string earlier;
  if (!reading.empty() && (timed_out || WIFSIGNALED(status) || out.find("bad_alloc") != std::string::npos)) {
    if (reading != file) earlier = " (or a file the scene " + file + " names before it)";
    file = reading;
  }
  if (timed_out)
    throw InputError(file, "", "could not be read safely: reading it took longer than " +
                                   std::to_string(int(kInputCheckSeconds)) + " s");
  if (WIFSIGNALED(status))
    throw InputError(file, "", "could not be read safely: reading it stopped the checking process (signal " +
                                   std::to_string(WTERMSIG(status)) + "); the file is corrupt or truncated" + earlier);
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 3;
  if (code == 0) return;
  if (code == 2) {  // file, field, message on three lines
    std::istringstream in(out);
    std::string f, field, msg;
    std::getline(in, f);
    std::getline(in, field);
    std::getline(in, msg, '\0');
    throw InputError(f, field, msg);
  }
  if (out.find("bad_alloc") != std::string::npos)
    throw InputError(file, "", "could not be read safely: reading it needs more than " +
                                   std::to_string(kInputCheckMemoryBytes >> 30) + " GiB (a corrupt size in the file?)");
  throw InputError(file, "", "could not be read: " + (out.empty() ? std::string("the check failed") : out));
}

}  // namespace

void setInputCheckExecutable(const std::string& path, const std::string& program) {
  checkExecutable() = path;
  checkProgram() = program;
}

void checkSceneInChild(const std::string& scene_json) { runChild({"scene", scene_json}, scene_json); }

void checkVdbInChild(const std::string& vdb, const std::string& grid) { runChild({"vdb", vdb, grid}, vdb); }

ReadingInputFile::ReadingInputFile(const std::string& path) {
  if (inChild()) std::fprintf(stderr, "%creading %s\n", kMark, escapeMarkPath(path).c_str());
}

ReadingInputFile::~ReadingInputFile() {
  if (inChild()) std::fprintf(stderr, "%cdone\n", kMark);
}

int runInputCheck(int argc, char** argv) {
  inChild() = true;
  const rlimit lim{kInputCheckMemoryBytes, kInputCheckMemoryBytes};
  ::setrlimit(RLIMIT_AS, &lim);
  try {
    const std::string kind = argc > 2 ? argv[2] : "";
    if (kind == "scene" && argc == 4) {
      loadScene(argv[3]);
    } else if (kind == "vdb" && argc == 5) {
      MediumKeyframe kf = Medium::readKeyframe(argv[3], argv[4], 0.0f);
      // As the daemon will hold it: the dense copy and the majorant grid are built too.
      Medium::heterogeneous("check", DensityQuantity::Extinction)->addKeyframe(std::move(kf));
    } else {
      std::fprintf(stderr, "usage: %s --check-input scene FILE | vdb FILE GRID\n", argc > 0 ? argv[0] : "smokevis");
      return 3;
    }
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s\n%s\n%s", e.file().c_str(), e.field().c_str(), e.message().c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s", e.what());
    return 3;
  }
  return 0;
}

}  // namespace smokevis
