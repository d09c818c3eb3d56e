#pragma once
// Cache snapshot container (".svcache"): a versioned, checksummed envelope around the cache's
// record payloads, so the daemon can write a scene's cache to disk and load it back.
//
//   magic     8 bytes  "SVCACHE1"
//   version   u32 LE   kSnapshotVersion (container layout)
//   meta_len  u32 LE,  meta JSON (UTF-8): scene id/digest, created, cache payload version, ...
//   count     u32 LE   number of sections
//   section   u16 LE name_len, name (record kind, e.g. "aric.surface"), u64 LE payload_len, payload
//   trailer   32 bytes SHA-256 of every preceding byte
//
// decodeSnapshot() checks magic, version, checksum and every length before it returns anything:
// a truncated or corrupt file is refused with an InputError, never half-loaded. The payload
// encoding of each section belongs to the cache implementation (serializeCacheState in
// cache/render_methods.h), which versions it through meta["payload_version"].
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace smokevis {

inline constexpr uint32_t kSnapshotVersion = 1;

struct SnapshotSection {
  std::string kind;     // record kind
  std::string payload;  // opaque bytes
};

struct CacheSnapshot {
  nlohmann::json meta = nlohmann::json::object();
  std::vector<SnapshotSection> sections;
};

std::string encodeSnapshot(const CacheSnapshot& snapshot);
// `file` names the source in error messages.
CacheSnapshot decodeSnapshot(std::string_view bytes, const std::string& file);

// Atomic write (temporary file, fsync, rename); returns the bytes written.
uint64_t writeSnapshotFile(const CacheSnapshot& snapshot, const std::string& path);
CacheSnapshot readSnapshotFile(const std::string& path);

}  // namespace smokevis
