// Path and id validation at the daemon's boundary.
#include "server/util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "server/config.h"

using namespace smokevis::server;
namespace fs = std::filesystem;

TEST(ServerUtil, SafeRelativePaths) {
  EXPECT_TRUE(isSafeRelativePath("scene.json"));
  EXPECT_TRUE(isSafeRelativePath("meshes/a.obj"));
  EXPECT_FALSE(isSafeRelativePath(""));
  EXPECT_FALSE(isSafeRelativePath("/etc/passwd"));
  EXPECT_FALSE(isSafeRelativePath("../x"));
  EXPECT_FALSE(isSafeRelativePath("a/../../x"));
  EXPECT_FALSE(isSafeRelativePath("a//b"));
  EXPECT_FALSE(isSafeRelativePath("./a"));
  EXPECT_FALSE(isSafeRelativePath("a\\..\\b"));
}

TEST(ServerUtil, Ids) {
  EXPECT_TRUE(isValidId("cornell-box_2.v1"));
  EXPECT_FALSE(isValidId(""));
  EXPECT_FALSE(isValidId(".hidden"));
  EXPECT_FALSE(isValidId("a/b"));
  EXPECT_FALSE(isValidId(std::string(65, 'a')));
}

TEST(ServerUtil, ResolveInsideRootRefusesSymlinkEscape) {
  const fs::path root = fs::temp_directory_path() / ("smokevis_root_" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root / "s");
  std::ofstream(root / "s" / "scene.json") << "{}";
  fs::create_directory_symlink("/etc", root / "etc");
  EXPECT_EQ(resolveInsideRoot(root.string(), "s/scene.json", "path"), fs::canonical(root / "s" / "scene.json").string());
  EXPECT_THROW(resolveInsideRoot(root.string(), "etc/hostname", "path"), smokevis::InputError);
  EXPECT_THROW(resolveInsideRoot(root.string(), "../x", "path"), smokevis::InputError);
  EXPECT_THROW(resolveInsideRoot(root.string(), "s/missing.json", "path"), smokevis::InputError);
  EXPECT_THROW(resolveInsideRoot("", "s/scene.json", "path"), PreconditionError);
  fs::remove_all(root);
}

TEST(ServerUtil, LoopbackDetection) {
  EXPECT_TRUE(isLoopbackAddress("127.0.0.1:50051"));
  EXPECT_TRUE(isLoopbackAddress("localhost:1"));
  EXPECT_TRUE(isLoopbackAddress("[::1]:50051"));
  EXPECT_TRUE(isLoopbackAddress("unix:run/smokevisd.sock"));  // a Unix socket, relative path
  EXPECT_FALSE(isLoopbackAddress("0.0.0.0:50051"));
  EXPECT_FALSE(isLoopbackAddress("[::]:50051"));
  EXPECT_FALSE(isLoopbackAddress("10.1.2.3:50051"));
}

TEST(ServerUtil, GuardedCallMapsErrorsToStatus) {
  auto code = [](auto f) { return guardedCall("t", [&]() -> grpc::Status { f(); return grpc::Status::OK; }).error_code(); };
  EXPECT_EQ(code([] { throw smokevis::InputError("f", "/x", "bad"); }), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(code([] { throw LimitError("big"); }), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(code([] { throw NotFoundError("no"); }), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(code([] { throw AuthError("who"); }), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(code([] { throw std::runtime_error("boom"); }), grpc::StatusCode::INTERNAL);
  EXPECT_EQ(code([] { throw 42; }), grpc::StatusCode::INTERNAL);
}

TEST(ServerConfigFile, UnknownFieldsAreErrors) {
  const fs::path p = fs::temp_directory_path() / ("smokevis_cfg_" + std::to_string(::getpid()) + ".json");
  std::ofstream(p) << R"({"max_concurrent_jobs": 3, "limits": {"max_spp": 64}})";
  ServerConfig c;
  loadConfigFile(p.string(), c);
  EXPECT_EQ(c.max_concurrent_jobs, 3);
  EXPECT_EQ(c.limits.max_spp, 64);
  std::ofstream(p) << R"({"limits": {"max_sp": 64}})";
  try {
    loadConfigFile(p.string(), c);
    FAIL();
  } catch (const smokevis::InputError& e) {
    EXPECT_EQ(e.field(), "/limits/max_sp");
  }
  fs::remove(p);
}
