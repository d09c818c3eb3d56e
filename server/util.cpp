#include "server/util.h"

#include <chrono>
#include <ctime>
#include <filesystem>
#include <random>

#include <spdlog/spdlog.h>

#include "core/error.h"

namespace smokevis::server {
namespace fs = std::filesystem;

std::string nowIso() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const int ms = int(std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[48];
  std::snprintf(out, sizeof out, "%s.%03dZ", buf, ms);
  return out;
}

std::string randomHex(int bytes) {
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  static const char* hex = "0123456789abcdef";
  std::string s;
  for (int i = 0; i < bytes; ++i) {
    const unsigned v = unsigned(rng() & 0xff);
    s += hex[v >> 4];
    s += hex[v & 15];
  }
  return s;
}

std::string newJobId() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%S", &tm);
  return std::string("j-") + buf + "-" + randomHex(4);
}

bool isValidId(const std::string& id) {
  if (id.empty() || id.size() > 64 || id[0] == '.') return false;
  for (char c : id)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-')) return false;
  return true;
}

bool isSafeRelativePath(const std::string& p) {
  if (p.empty() || p.size() > 512 || p[0] == '/') return false;
  size_t start = 0;
  while (start <= p.size()) {
    size_t end = p.find('/', start);
    if (end == std::string::npos) end = p.size();
    const std::string part = p.substr(start, end - start);
    if (part.empty() || part == "." || part == "..") return false;
    for (char c : part)
      if (c == '\\' || c == '\0' || static_cast<unsigned char>(c) < 0x20) return false;
    start = end + 1;
  }
  return true;
}

std::string resolveInsideRoot(const std::string& root, const std::string& rel, const std::string& what) {
  if (root.empty()) throw PreconditionError("server-side paths are disabled (the daemon has no scene_root configured)");
  if (!isSafeRelativePath(rel))
    throw InputError(rel, what, "must be a relative path inside the server's scene root (no '..', not absolute)");
  std::error_code ec;
  const fs::path r = fs::canonical(root, ec);
  if (ec) throw PreconditionError("the configured scene root " + root + " does not exist");
  const fs::path p = fs::canonical(r / rel, ec);
  if (ec) throw InputError(rel, what, "no such file under the scene root");
  const std::string rs = r.string() + "/", ps = p.string();
  if (ps.compare(0, rs.size(), rs) != 0)
    throw InputError(rel, what, "resolves (through a symbolic link) outside the scene root; refused");
  return ps;
}

grpc::Status guardedCall(const char* rpc, const std::function<grpc::Status()>& f) {
  try {
    return f();
  } catch (const AuthError& e) {
    return {grpc::StatusCode::UNAUTHENTICATED, e.what()};
  } catch (const InputError& e) {
    spdlog::info("{}: invalid argument: {}", rpc, e.what());
    return {grpc::StatusCode::INVALID_ARGUMENT, e.what()};
  } catch (const LimitError& e) {
    spdlog::info("{}: limit: {}", rpc, e.what());
    return {grpc::StatusCode::RESOURCE_EXHAUSTED, e.what()};
  } catch (const NotFoundError& e) {
    return {grpc::StatusCode::NOT_FOUND, e.what()};
  } catch (const PreconditionError& e) {
    return {grpc::StatusCode::FAILED_PRECONDITION, e.what()};
  } catch (const std::bad_alloc&) {
    spdlog::error("{}: out of memory", rpc);
    return {grpc::StatusCode::RESOURCE_EXHAUSTED, "the daemon ran out of memory for this request"};
  } catch (const std::exception& e) {
    spdlog::error("{}: internal error: {}", rpc, e.what());
    return {grpc::StatusCode::INTERNAL, std::string("internal error: ") + e.what()};
  } catch (...) {
    spdlog::error("{}: unknown internal error", rpc);
    return {grpc::StatusCode::INTERNAL, "internal error"};
  }
}

}  // namespace smokevis::server
