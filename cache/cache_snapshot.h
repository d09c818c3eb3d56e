#pragma once
// Per-section (de)serialisation of a CacheState for daemon snapshots (cache/snapshot.h container;
// serializeCacheState / deserializeCacheState in cache/render_methods.h are built on this table).
// Each record kind owns one section and one codec: `encode` returns false when the state holds
// nothing of its kind (no section written), `decode` fills its part of a fresh CacheState or throws
// InputError(file, "sections/<kind>", ...). A cache adds its records by adding one entry to
// snapshotSectionCodecs() (cache/cache_snapshot.cpp); the payload encodings version themselves
// (first u32 of each payload), meta["payload_version"] versions the set of sections.
//
// Sections: "aric.surface", "mdic.surface", "hmdic.surface" (self-contained record sets),
// "aric.volume" (the volume ARIC cache of `--method aric` on a scene with static media) and
// "aric.spatiotemporal" (the spatio-temporal surface + volume records of studies on smoke with
// keyframes). The last two hold references to the scene and its tracer, so they are decoded
// against the scene the snapshot is restored into (SnapshotScene; the daemon restores per scene
// and checks the scene's digest first); without one they are refused. The cache keys name the
// scene and tracer by address (cache/volume_methods.cpp, spatiotemporal_methods.cpp): a snapshot
// stores them with the addresses replaced by "<scene>" / "<tracer>", and restore puts the
// restoring scene's addresses back, so the next study on that scene finds its records.
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace smokevis {

struct CacheState;
struct Scene;
class RayTracer;

// The scene a CacheState belongs to (both null: unknown; scene-bound sections are then refused at
// decode and their keys written unchanged at encode).
struct SnapshotScene {
  const Scene* scene = nullptr;
  const RayTracer* tracer = nullptr;
};

struct SnapshotSectionCodec {
  std::string kind;  // section name, e.g. "aric.surface"
  std::function<bool(const CacheState&, const SnapshotScene&, std::string* payload)> encode;
  std::function<void(std::string_view payload, CacheState* state, const SnapshotScene&, const std::string& file)>
      decode;
};

const std::vector<SnapshotSectionCodec>& snapshotSectionCodecs();

// 1: surface records only; 2: + aric.volume, aric.spatiotemporal, keys without addresses.
inline constexpr int kCachePayloadVersion = 2;

}  // namespace smokevis
