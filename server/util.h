#pragma once
// Small helpers of the daemon: ids, timestamps, safe relative paths, gRPC status mapping.
#include <functional>
#include <stdexcept>
#include <string>

#include <grpcpp/grpcpp.h>

namespace smokevis::server {

// Errors that map to gRPC codes at the RPC boundary (InputError maps to INVALID_ARGUMENT).
struct LimitError : std::runtime_error {  // RESOURCE_EXHAUSTED
  using std::runtime_error::runtime_error;
};
struct NotFoundError : std::runtime_error {  // NOT_FOUND
  using std::runtime_error::runtime_error;
};
struct PreconditionError : std::runtime_error {  // FAILED_PRECONDITION
  using std::runtime_error::runtime_error;
};
struct AuthError : std::runtime_error {  // UNAUTHENTICATED
  using std::runtime_error::runtime_error;
};

// ISO 8601 UTC with milliseconds: 2026-12-13T20:03:17.123Z
std::string nowIso();
// "j-20261213T200317-1a2b3c4d": sortable by time, random suffix.
std::string newJobId();
std::string randomHex(int bytes);

// Ids of scenes and snapshots: [A-Za-z0-9._-]{1,64}, not starting with '.'.
bool isValidId(const std::string& id);
// A relative path of an uploaded file: '/'-separated, no empty, "." or ".." components, not
// absolute, no backslashes or NULs, at most 512 bytes.
bool isSafeRelativePath(const std::string& path);
// `rel` inside `root` after resolving symlinks; throws InputError when it escapes or is missing.
std::string resolveInsideRoot(const std::string& root, const std::string& rel, const std::string& what);

// Runs `f`, mapping every exception to a gRPC status (the RPC boundary: nothing escapes).
grpc::Status guardedCall(const char* rpc, const std::function<grpc::Status()>& f);

}  // namespace smokevis::server
