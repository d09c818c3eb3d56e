#include "cache/cache_snapshot.h"

#include <cmath>
#include <set>
#include <sstream>

#include "cache/cache_state.h"
#include "cache/record_codec.h"
#include "cache/snapshot.h"
#include "core/error.h"

namespace smokevis {

namespace {
// Every field of these is in the codecs below (cache/record_codec.h for the records): a new field
// changes the size and stops the build here until it is written too.
static_assert(sizeof(AricRecord) == 5504, "AricRecord changed: update its fields() in cache/record_codec.h");
static_assert(sizeof(VolumeRecord) == 6168, "VolumeRecord changed: update its fields() in cache/record_codec.h");
static_assert(sizeof(VolumeCacheParams) == 72, "VolumeCacheParams changed: update the aric.volume codec");
static_assert(sizeof(LifetimeParams) == 24, "LifetimeParams changed: update the aric.spatiotemporal codec");
// (CacheParams::volume_zone, a u8 after grow_lifetimes, took padding: 96 bytes with it and without.)
static_assert(sizeof(CacheParams) == 96, "CacheParams changed: update the aric.spatiotemporal codec");
static_assert(sizeof(RenderSettings) == 32, "RenderSettings changed: update the aric.spatiotemporal codec");

std::string addressOf(const void* p) {
  std::ostringstream o;
  o << p;  // as the keys print them (cache/volume_methods.cpp, spatiotemporal_methods.cpp)
  return o.str();
}
// Replaces the whole space-separated token `from` by `to` in key.
std::string replaceToken(std::string key, const std::string& from, const std::string& to) {
  if (from.empty()) return key;
  for (size_t at = key.find(from); at != std::string::npos; at = key.find(from, at)) {
    const size_t end = at + from.size();
    if ((at == 0 || key[at - 1] == ' ') && (end == key.size() || key[end] == ' ')) {
      key.replace(at, from.size(), to);
      at += to.size();
    } else {
      at = end;
    }
  }
  return key;
}
constexpr const char* kSceneToken = "<scene>";
constexpr const char* kTracerToken = "<tracer>";
std::string portableKey(const std::string& key, const SnapshotScene& sc) {
  std::string k = key;
  if (sc.scene) k = replaceToken(k, addressOf(sc.scene), kSceneToken);
  if (sc.tracer) k = replaceToken(k, addressOf(sc.tracer), kTracerToken);
  return k;
}
std::string localKey(const std::string& key, const SnapshotScene& sc) {
  std::string k = key;
  if (sc.scene) k = replaceToken(k, kSceneToken, addressOf(sc.scene));
  if (sc.tracer) k = replaceToken(k, kTracerToken, addressOf(sc.tracer));
  return k;
}

// A cache's section payload: u32-length-prefixed parameter key (so a restored cache is reused by
// renders with the same parameters; addresses replaced by tokens), then write(w, cache);
// read(r, scene) -> unique_ptr<Cache> decodes it.
template <class Cache, class Write, class Read>
SnapshotSectionCodec keyedCodec(const std::string& kind, std::unique_ptr<Cache> CacheState::*cache,
                                std::string CacheState::*key, Write write, Read read) {
  SnapshotSectionCodec c;
  c.kind = kind;
  c.encode = [cache, key, write](const CacheState& st, const SnapshotScene& sc, std::string* payload) {
    if (!(st.*cache)) return false;
    RecordWriter w;
    w.str(portableKey(st.*key, sc));
    write(w, *(st.*cache));
    *payload = std::move(w.bytes());
    return true;
  };
  c.decode = [cache, key, kind, read](std::string_view payload, CacheState* st, const SnapshotScene& sc,
                                      const std::string& file) {
    RecordReader r(payload, file, kind);
    st->*key = localKey(r.str(), sc);
    st->*cache = read(r, sc);
  };
  return c;
}
// The surface caches (self-contained: no scene needed).
template <class Cache>
SnapshotSectionCodec surfaceCodec(const std::string& kind, std::unique_ptr<Cache> CacheState::*cache,
                                  std::string CacheState::*key) {
  return keyedCodec(
      kind, cache, key, [](RecordWriter& w, const Cache& c) { c.serialize(w); },
      [](RecordReader& r, const SnapshotScene&) { return Cache::deserialize(r); });
}

void requireScene(const SnapshotScene& sc, RecordReader& r) {
  if (!sc.scene || !sc.tracer)
    r.fail("these records refer to their scene; restore them into the scene they were taken of");
}

// ---- aric.volume: VolumeCacheParams, then the records in id order ------------------------------
// 2: VolumeCacheParams::sphere_a after render_step. Layout 1 is still read, with sphere_a = 1 (its
// spherical zones had the radius R itself). (sphere_a took padding: the struct stays 72 bytes.)
constexpr uint32_t kVolumePayloadVersion = 2;

template <class IO, class P>
  requires FieldsOf<P, VolumeCacheParams>
void fields(IO& io, P& p, uint32_t version = kVolumePayloadVersion) {
  for (auto* v : {&p.chi, &p.rho, &p.medium_variation, &p.rmin, &p.rmax}) io.field(*v);
  for (auto* v : {&p.record_samples, &p.direct_samples, &p.fit_samples, &p.fill_stride, &p.fill_steps,
                  &p.probe_samples, &p.max_rounds})
    io.field(*v);
  io.field(p.render_step);
  if (version >= 2) io.field(p.sphere_a);
  io.field(p.zone);
  io.field(p.volume_source_gradients);
  io.field(p.time);
  io.field(p.seed);
}
void checkVolumeParams(RecordReader& r, const VolumeCacheParams& p) {
  if (p.zone > VolumeCacheParams::Zone::SphereHarmonic) r.fail("volume zone kind out of range");
  for (float v : {p.chi, p.rho, p.medium_variation, p.rmin, p.rmax, p.render_step, p.sphere_a, p.time})
    if (!std::isfinite(v)) r.fail("volume cache parameters not finite");
  if (!(p.chi > 0) || !(p.sphere_a > 0) || p.record_samples < 1 || p.direct_samples < 0 || p.fit_samples < 1 || p.fill_stride < 1 ||
      p.fill_steps < 1 || p.probe_samples < 0 || p.max_rounds < 1)
    r.fail("volume cache parameters out of range");
}

// Record i of a section: its id is its position, every value finite.
template <class Record>
void checkRecord(RecordReader& r, const Record& R, uint64_t i, const char* what) {
  if (R.id != i) r.fail(std::string(what) + " " + std::to_string(i) + " has id " + std::to_string(R.id));
  if (!R.isFinite()) r.fail(std::string(what) + " " + std::to_string(i) + " is not finite");
}

void writeVolumeCache(RecordWriter& w, const VolumeCache& c) {
  w.u<uint32_t>(kVolumePayloadVersion);
  fields(w, c.params());
  w.u<uint64_t>(c.records().size());
  for (const VolumeRecord& R : c.records()) fields(w, R);
}
std::unique_ptr<VolumeCache> readVolumeCache(RecordReader& r, const SnapshotScene& sc) {
  const uint32_t version = r.u<uint32_t>();
  if (version < 1 || version > kVolumePayloadVersion)
    r.fail("volume record layout " + std::to_string(version) + " (this build reads 1 to " +
           std::to_string(kVolumePayloadVersion) + ")");
  VolumeCacheParams p;
  if (version < 2) p.sphere_a = 1.0f;
  fields(r, p, version);
  checkVolumeParams(r, p);
  requireScene(sc, r);
  // Re-inserted in id order: the same boxes, octree and fluence sum as the original.
  auto cache = std::make_unique<VolumeCache>(*sc.scene, *sc.tracer, p);
  const uint64_t n = r.count(kVolumeRecordBytes);
  for (uint64_t i = 0; i < n; ++i) {
    VolumeRecord R;
    fields(r, R);
    checkRecord(r, R, i, "volume record");
    cache->insert(R);
  }
  if (!r.atEnd()) r.fail("trailing bytes after the last volume record");
  return cache;
}
}  // namespace

// ---- aric.spatiotemporal: the construction parameters, the time axis, the observer path, the
// stream counter and the records with their stream keys (friend of SpatioTemporalAric) ----------
struct SpatioTemporalAricCodec {
  // 2: CacheParams::volume_zone after grow_lifetimes. Layout 1 (written before the zone kind existed,
  // when every volume record was adaptive) is still read, as adaptive.
  // 3: RenderSettings::edge_spp after time (layouts 1-2 read as automatic, -1: a render setting,
  // the records do not depend on it).
  static constexpr uint32_t kVersion = 3;

  // The construction parameters (SpatioTemporalAric's constructor derives the rest from them).
  template <class IO, class C, class R, class L>
  static void parameters(IO& io, C& p, R& rs, L& lp, uint32_t version = kVersion) {
    for (auto* v : {&p.rho, &p.alpha_max_deg, &p.rmin, &p.rmax}) io.field(*v);
    io.field(p.record_samples);
    io.field(p.a);
    io.field(p.chi);
    io.field(p.grow_lifetimes);
    if (version >= 2) io.field(p.volume_zone);
    io.field(p.records_png);
    io.field(rs.spp);
    io.field(rs.seed);
    io.field(rs.threads);
    io.field(rs.time);
    if (version >= 3) io.field(rs.edge_spp);
    io.field(lp.max_steps);
    io.field(lp.rho);
    io.field(lp.checks);
    for (auto* b : {&lp.adapt_visibility, &lp.adapt_photometry, &lp.extrapolate_fades, &lp.grow}) io.field(*b);
  }

  static void write(RecordWriter& w, const SpatioTemporalAric& c) {
    w.u<uint32_t>(kVersion);
    parameters(w, c.params_, c.rs_, c.lp_);
    w.u<uint64_t>(c.axis_.times().size());
    for (double t : c.axis_.times()) w.d(t);
    w.u<uint64_t>(c.path_.size());
    for (const StudyInstant& in : c.path_) {
      w.d(in.time);
      fields(w, in.camera);
    }
    w.u<uint64_t>(c.next_key_);
    w.u<uint64_t>(c.surf_.size());
    for (size_t i = 0; i < c.surf_.size(); ++i) {
      fields(w, c.surf_[i]);
      w.u<uint64_t>(c.surf_meta_[i].key);
      w.f(c.surf_meta_[i].floor);
    }
    w.u<uint64_t>(c.vol_.size());
    for (size_t i = 0; i < c.vol_.size(); ++i) {
      fields(w, c.vol_[i]);
      w.u<uint64_t>(c.vol_key_[i]);
    }
  }

  static std::unique_ptr<SpatioTemporalAric> read(RecordReader& r, const SnapshotScene& sc) {
    const uint32_t version = r.u<uint32_t>();
    if (version < 1 || version > kVersion)
      r.fail("spatio-temporal record layout " + std::to_string(version) + " (this build reads 1 to " +
             std::to_string(kVersion) + ")");
    CacheParams p;
    RenderSettings rs;
    LifetimeParams lp;
    parameters(r, p, rs, lp, version);
    if (p.volume_zone > VolumeZone::SphereHarmonic) r.fail("volume zone kind out of range");
    if (rs.spp < 1 || !std::isfinite(rs.time) || !std::isfinite(lp.rho)) r.fail("render settings out of range");
    std::vector<double> times(r.count(8));
    for (double& t : times) t = r.d();
    for (size_t i = 0; i < times.size(); ++i)
      if (!std::isfinite(times[i]) || (i > 0 && !(times[i] > times[i - 1])))
        r.fail("keyframe times not finite and strictly increasing");
    std::vector<StudyInstant> path(r.count(8 + 48));
    for (StudyInstant& in : path) {
      in.time = r.d();
      fields(r, in.camera);
      if (!std::isfinite(in.time) || in.camera.width < 1 || in.camera.height < 1)
        r.fail("observer path out of range");
    }
    requireScene(sc, r);
    std::unique_ptr<SpatioTemporalAric> c;
    try {
      c = std::make_unique<SpatioTemporalAric>(*sc.scene, *sc.tracer, p, rs, lp);
    } catch (const InputError& e) {
      r.fail(std::string("cache parameters refused: ") + e.what());
    }
    c->axis_ = TimeAxis(std::move(times));
    c->path_ = std::move(path);
    c->next_key_ = r.u<uint64_t>();
    const int N = c->axis_.size();
    // count, then per record its fields and its stream data (extra(), extra_bytes long).
    auto readLives = [&](auto& out, size_t payload_bytes, size_t extra_bytes, const char* what, auto&& extra) {
      const uint64_t n = r.count(temporalRecordBytes(payload_bytes) + extra_bytes);
      out.reserve(n);
      for (uint64_t i = 0; i < n; ++i) {
        typename std::decay_t<decltype(out)>::value_type R;
        fields(r, R);
        const std::string at = std::string(what) + " " + std::to_string(i);
        if (R.id != i) r.fail(at + " has id " + std::to_string(R.id));
        if (!(R.r_s.isFinite() && R.r_m.isFinite() && R.r_e.isFinite())) r.fail(at + " is not finite");
        if (R.n_s < 0 || R.n_e < R.n_s || R.n_e >= std::max(N, 1) || !std::isfinite(R.t_s) || !std::isfinite(R.t_m) ||
            !std::isfinite(R.t_e) || R.t_e < R.t_s)
          r.fail(at + " has a lifetime outside the time axis");
        out.push_back(std::move(R));
        extra();
      }
    };
    readLives(c->surf_, kAricRecordBytes, 12, "spatio-temporal surface record", [&] {
      SpatioTemporalAric::SurfaceMeta m;
      m.key = r.u<uint64_t>();
      m.floor = r.f();
      c->surf_meta_.push_back(m);
    });
    readLives(c->vol_, kVolumeRecordBytes, 8, "spatio-temporal volume record",
              [&] { c->vol_key_.push_back(r.u<uint64_t>()); });
    if (!r.atEnd()) r.fail("trailing bytes after the last spatio-temporal record");
    return c;
  }
};

const std::vector<SnapshotSectionCodec>& snapshotSectionCodecs() {
  static const std::vector<SnapshotSectionCodec> codecs = {
      surfaceCodec<AricCache>("aric.surface", &CacheState::aric, &CacheState::aric_key),
      surfaceCodec<WardCache>("mdic.surface", &CacheState::mdic, &CacheState::mdic_key),
      surfaceCodec<WardCache>("hmdic.surface", &CacheState::hmdic, &CacheState::hmdic_key),
      keyedCodec("aric.volume", &CacheState::volume, &CacheState::volume_key, writeVolumeCache, readVolumeCache),
      keyedCodec("aric.spatiotemporal", &CacheState::temporal, &CacheState::temporal_key,
                 SpatioTemporalAricCodec::write, SpatioTemporalAricCodec::read),
  };
  return codecs;
}

CacheSnapshot serializeCacheState(const CacheState& state, const Scene* scene, const RayTracer* tracer) {
  const SnapshotScene sc{scene, tracer};
  CacheSnapshot s;
  s.meta["payload_version"] = kCachePayloadVersion;
  for (const SnapshotSectionCodec& c : snapshotSectionCodecs()) {
    SnapshotSection sec;
    sec.kind = c.kind;
    if (c.encode(state, sc, &sec.payload)) s.sections.push_back(std::move(sec));
  }
  return s;
}

std::shared_ptr<CacheState> deserializeCacheState(const CacheSnapshot& s, const std::string& file, const Scene* scene,
                                                  const RayTracer* tracer) {
  const SnapshotScene sc{scene, tracer};
  const int version = s.meta.contains("payload_version") && s.meta["payload_version"].is_number_integer()
                          ? s.meta["payload_version"].get<int>()
                          : -1;
  if (version != kCachePayloadVersion)
    throw InputError(file, "meta/payload_version",
                     "snapshot record format " + (version < 0 ? std::string("missing") : std::to_string(version)) +
                         " is not the one this build reads (" + std::to_string(kCachePayloadVersion) +
                         (version >= 0 && version < kCachePayloadVersion
                              ? "): it was written by an older smokevisd; take a new snapshot"
                              : ")"));
  auto state = makeCacheState();
  std::set<std::string> seen;
  for (const SnapshotSection& sec : s.sections) {
    const SnapshotSectionCodec* codec = nullptr;
    for (const SnapshotSectionCodec& c : snapshotSectionCodecs())
      if (c.kind == sec.kind) codec = &c;
    if (!codec) throw InputError(file, "sections", "unknown record section '" + sec.kind + "'");
    if (!seen.insert(sec.kind).second) throw InputError(file, "sections/" + sec.kind, "section appears twice");
    codec->decode(sec.payload, state.get(), sc, file);
  }
  return state;
}

}  // namespace smokevis
