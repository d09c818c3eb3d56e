#pragma once
// Per-section (de)serialisation of a CacheState for daemon snapshots (cache/snapshot.h container;
// serializeCacheState / deserializeCacheState in cache/render_methods.h are built on this table).
// Each record kind owns one section and one codec: `encode` returns false when the state holds
// nothing of its kind (no section written), `decode` fills its part of a fresh CacheState or throws
// InputError(file, "sections/<kind>", ...). A cache adds its records by adding one entry to
// snapshotSectionCodecs() (cache/cache_snapshot.cpp); the payload encodings version themselves
// (first u32 of each payload), meta["payload_version"] versions the set of sections.
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace smokevis {

struct CacheState;

struct SnapshotSectionCodec {
  std::string kind;  // section name, e.g. "aric.surface"
  std::function<bool(const CacheState&, std::string* payload)> encode;
  std::function<void(std::string_view payload, CacheState* state, const std::string& file)> decode;
};

const std::vector<SnapshotSectionCodec>& snapshotSectionCodecs();

inline constexpr int kCachePayloadVersion = 1;

}  // namespace smokevis
