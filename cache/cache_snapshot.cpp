#include "cache/cache_snapshot.h"

#include <set>

#include "cache/cache_state.h"
#include "cache/record_codec.h"
#include "cache/snapshot.h"
#include "core/error.h"

namespace smokevis {

namespace {
// A cache's section payload: u32-length-prefixed parameter key (so a restored cache is reused by
// renders with the same parameters), then the cache's own encoding.
template <class Cache>
SnapshotSectionCodec surfaceCodec(const std::string& kind, std::unique_ptr<Cache> CacheState::*cache,
                                  std::string CacheState::*key) {
  SnapshotSectionCodec c;
  c.kind = kind;
  c.encode = [cache, key](const CacheState& st, std::string* payload) {
    if (!(st.*cache)) return false;
    RecordWriter w;
    w.str(st.*key);
    (st.*cache)->serialize(w);
    *payload = std::move(w.bytes());
    return true;
  };
  c.decode = [cache, key, kind](std::string_view payload, CacheState* st, const std::string& file) {
    RecordReader r(payload, file, kind);
    st->*key = r.str();
    st->*cache = Cache::deserialize(r);
  };
  return c;
}
}  // namespace

const std::vector<SnapshotSectionCodec>& snapshotSectionCodecs() {
  static const std::vector<SnapshotSectionCodec> codecs = {
      surfaceCodec<AricCache>("aric.surface", &CacheState::aric, &CacheState::aric_key),
      surfaceCodec<WardCache>("mdic.surface", &CacheState::mdic, &CacheState::mdic_key),
      surfaceCodec<WardCache>("hmdic.surface", &CacheState::hmdic, &CacheState::hmdic_key),
      // Volume / spatio-temporal records: add their codecs here.
  };
  return codecs;
}

CacheSnapshot serializeCacheState(const CacheState& state) {
  CacheSnapshot s;
  s.meta["payload_version"] = kCachePayloadVersion;
  for (const SnapshotSectionCodec& c : snapshotSectionCodecs()) {
    SnapshotSection sec;
    sec.kind = c.kind;
    if (c.encode(state, &sec.payload)) s.sections.push_back(std::move(sec));
  }
  return s;
}

std::shared_ptr<CacheState> deserializeCacheState(const CacheSnapshot& s, const std::string& file) {
  if (s.meta.value("payload_version", -1) != kCachePayloadVersion)
    throw InputError(file, "meta/payload_version", "snapshot written by a different cache version");
  auto state = makeCacheState();
  std::set<std::string> seen;
  for (const SnapshotSection& sec : s.sections) {
    const SnapshotSectionCodec* codec = nullptr;
    for (const SnapshotSectionCodec& c : snapshotSectionCodecs())
      if (c.kind == sec.kind) codec = &c;
    if (!codec) throw InputError(file, "sections", "unknown record section '" + sec.kind + "'");
    if (!seen.insert(sec.kind).second) throw InputError(file, "sections/" + sec.kind, "section appears twice");
    codec->decode(sec.payload, state.get(), file);
  }
  return state;
}

}  // namespace smokevis
