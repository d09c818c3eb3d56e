// Record sections of cache snapshots (cache/cache_snapshot.h): ARIC, Ward, volume ARIC and
// spatio-temporal records round-trip bit-exactly through the snapshot file format, a restored state
// renders the same image as the original and keeps being reused (also by a copy of the scene, as
// after a daemon restart), and damaged or old-version sections are refused with InputError.
#include "cache/cache_snapshot.h"

#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <sstream>

#include "cache/cache_state.h"
#include "cache/render_methods.h"
#include "cache/snapshot.h"
#include "core/error.h"
#include "core/geometry.h"
#include "tests/cache/volume_test_scenes.h"
#include "tests/common/test_scenes.h"

using namespace smokevis;
using namespace smokevis::testing;

namespace {
struct Filled {
  Scene scene;
  std::shared_ptr<CacheState> state = makeCacheState();
  std::map<std::string, Image> images;
};

// One state holding records of all three surface caches.
Filled& filled() {
  static Filled* f = [] {
    auto* f = new Filled;
    f->scene = smallCornellLikeBox(20, 20);
    RayTracer tracer(f->scene);
    CacheParams p;
    p.record_samples = 32;
    RenderSettings rs;
    rs.spp = 2;
    rs.threads = 2;
    for (const std::string m : {"aric", "mdic", "hmdic"})
      f->images[m] = renderWithMethod(m, f->scene, tracer, f->scene.camera, rs, p, f->state.get()).image;
    return f;
  }();
  return *f;
}

bool sameBits(const void* a, const void* b, size_t n) { return std::memcmp(a, b, n) == 0; }
bool sameSpectrum(const Spectrum& a, const Spectrum& b) { return sameBits(a.v.data(), b.v.data(), sizeof a.v); }

CacheSnapshot throughFile(const CacheSnapshot& s) { return decodeSnapshot(encodeSnapshot(s), "t.svcache"); }
}  // namespace

TEST(CacheSnapshot, AricAndWardRecordsRoundTripBitExact) {
  Filled& f = filled();
  const CacheSnapshot snap = throughFile(serializeCacheState(*f.state));
  ASSERT_EQ(snap.sections.size(), 3u);
  const auto back = deserializeCacheState(snap, "t.svcache");
  ASSERT_TRUE(back->aric && back->mdic && back->hmdic);
  EXPECT_EQ(back->aric_key, f.state->aric_key);
  const auto& a = f.state->aric->records();
  const auto& b = back->aric->records();
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 0u);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(sameBits(&a[i].p, &b[i].p, sizeof(Vec3)) && sameBits(&a[i].n, &b[i].n, sizeof(Vec3)) &&
                sameBits(&a[i].u, &b[i].u, sizeof(Vec3)) && sameBits(&a[i].v, &b[i].v, sizeof(Vec3)))
        << i;
    EXPECT_TRUE(sameBits(a[i].len, b[i].len, sizeof a[i].len)) << i;
    EXPECT_TRUE(sameSpectrum(a[i].E, b[i].E)) << i;
    for (int k = 0; k < kAricAxes; ++k)
      EXPECT_TRUE(sameSpectrum(a[i].G1[k], b[i].G1[k]) && sameSpectrum(a[i].G2[k], b[i].G2[k]) &&
                  sameSpectrum(a[i].Grot1[k], b[i].Grot1[k]) && sameSpectrum(a[i].Grot2[k], b[i].Grot2[k]))
          << i << " axis " << k;
    EXPECT_EQ(a[i].E_stderr_lux, b[i].E_stderr_lux);
    EXPECT_EQ(a[i].id, b[i].id);
  }
  for (auto [x, y] : {std::pair{f.state->mdic.get(), back->mdic.get()}, {f.state->hmdic.get(), back->hmdic.get()}}) {
    ASSERT_EQ(x->records().size(), y->records().size());
    for (size_t i = 0; i < x->records().size(); ++i) {
      const WardRecord &r = x->records()[i], &s = y->records()[i];
      EXPECT_TRUE(sameBits(&r.p, &s.p, sizeof(Vec3)) && sameBits(&r.n, &s.n, sizeof(Vec3)) && sameSpectrum(r.E, s.E) &&
                  sameBits(&r.R, &s.R, 4) && sameBits(&r.R0, &s.R0, 4) && sameBits(&r.rmin_hit, &s.rmin_hit, 4))
          << i;
      for (int j = 0; j < 3; ++j) EXPECT_TRUE(sameSpectrum(r.gt[j], s.gt[j]) && sameSpectrum(r.gr[j], s.gr[j])) << i;
    }
    EXPECT_EQ(x->settings().variant, y->settings().variant);
  }
  EXPECT_EQ(cacheStateStats(*back)["records"], cacheStateStats(*f.state)["records"]);
  // Serialising the restored state gives the same bytes.
  EXPECT_EQ(encodeSnapshot(serializeCacheState(*back)), encodeSnapshot(serializeCacheState(*f.state)));
}

TEST(CacheSnapshot, RestoredStateRendersTheSameImageWithoutNewRecords) {
  Filled& f = filled();
  const auto back = deserializeCacheState(throughFile(serializeCacheState(*f.state)), "t.svcache");
  RayTracer tracer(f.scene);
  CacheParams p;
  p.record_samples = 32;
  RenderSettings rs;
  rs.spp = 2;
  rs.threads = 2;
  for (const std::string m : {"aric", "mdic", "hmdic"}) {
    // The original state and the restored one, rendered the same way (for HMDIC both add the same
    // few records: its clamping shrinks radii after the fact).
    const MethodResult a = renderWithMethod(m, f.scene, tracer, f.scene.camera, rs, p, f.state.get());
    const MethodResult b = renderWithMethod(m, f.scene, tracer, f.scene.camera, rs, p, back.get());
    EXPECT_EQ(a.stats["records"], b.stats["records"]) << m;
    ASSERT_EQ(a.image.pixels.size(), b.image.pixels.size());
    for (size_t i = 0; i < a.image.pixels.size(); ++i)
      ASSERT_TRUE(sameSpectrum(a.image.pixels[i], b.image.pixels[i]))
          << m << " pixel " << i;
    if (m != "hmdic") {
      EXPECT_EQ(b.stats["records_created"].get<int>(), 0) << m << ": the restored records are reused";
      for (size_t i = 0; i < b.image.pixels.size(); ++i)
        ASSERT_TRUE(sameSpectrum(f.images[m].pixels[i], b.image.pixels[i]))
            << m << " pixel " << i << " differs from the image rendered when the records were made";
    }
  }
}

TEST(CacheSnapshot, DamagedSectionsAreRefused) {
  Filled& f = filled();
  const CacheSnapshot good = serializeCacheState(*f.state);
  for (size_t s = 0; s < good.sections.size(); ++s) {
    const std::string& payload = good.sections[s].payload;
    const std::string kind = good.sections[s].kind;
    auto refused = [&](const std::string& bad, const char* what) {
      CacheSnapshot c = good;
      c.sections[s].payload = bad;
      try {
        deserializeCacheState(c, "t.svcache");
        ADD_FAILURE() << kind << ": " << what << " accepted";
      } catch (const InputError& e) {
        EXPECT_EQ(e.file(), "t.svcache");
        EXPECT_NE(std::string(e.what()).find(kind), std::string::npos) << e.what();
      }
    };
    for (size_t n : {size_t(0), size_t(3), size_t(60), payload.size() / 2, payload.size() - 1})
      refused(payload.substr(0, n), "truncated payload");
    refused(payload + "x", "trailing byte");
    // A NaN written over the first record's first float (after key, header, settings and world).
    std::string nan = payload;
    const uint32_t key_len = uint8_t(nan[0]) | uint32_t(uint8_t(nan[1])) << 8;
    const size_t header = kind == "aric.surface" ? 4 + 4 * 9 + 8 + 4 + 24 + 8 : 4 + 1 + 4 * 7 + 8 + 24 + 8;
    const size_t at = 4 + key_len + header;
    ASSERT_LT(at + 4, nan.size());
    const uint32_t qnan = 0x7fc00000u;
    std::memcpy(&nan[at], &qnan, 4);
    refused(nan, "NaN record");
    // A record count larger than the payload.
    std::string big = payload;
    std::memset(&big[at - 8], 0xff, 8);
    refused(big, "huge record count");
  }
  CacheSnapshot twice = good;
  twice.sections.push_back(good.sections[0]);
  EXPECT_THROW(deserializeCacheState(twice, "t.svcache"), InputError);
  CacheSnapshot unknown = good;
  unknown.sections.push_back({"no.such.kind", ""});
  EXPECT_THROW(deserializeCacheState(unknown, "t.svcache"), InputError);
  CacheSnapshot old = good;
  old.meta["payload_version"] = 0;
  EXPECT_THROW(deserializeCacheState(old, "t.svcache"), InputError);
}

// ---- volume and spatio-temporal records (issue 5): they refer to their scene, so they are restored
// against one; a copy of the scene (another address, as after a daemon restart) finds them. ------
namespace {
bool sameVolume(const VolumeRecord& a, const VolumeRecord& b) {
  bool same = sameBits(&a.p, &b.p, sizeof(Vec3)) && sameBits(a.len, b.len, sizeof a.len) && a.spherical == b.spherical &&
              sameSpectrum(a.phi, b.phi) && sameBits(&a.phi_stderr_rel, &b.phi_stderr_rel, 4) && a.id == b.id &&
              a.fade == b.fade;
  for (int k = 0; k < kVolumeAxes; ++k) same = same && sameSpectrum(a.G1[k], b.G1[k]) && sameSpectrum(a.G2[k], b.G2[k]);
  return same;
}
bool sameSurface(const AricRecord& a, const AricRecord& b) {
  bool same = sameBits(&a.p, &b.p, sizeof(Vec3)) && sameBits(&a.n, &b.n, sizeof(Vec3)) &&
              sameBits(&a.u, &b.u, sizeof(Vec3)) && sameBits(&a.v, &b.v, sizeof(Vec3)) &&
              sameBits(a.len, b.len, sizeof a.len) && sameSpectrum(a.E, b.E) &&
              sameBits(&a.E_stderr_lux, &b.E_stderr_lux, 4) && a.id == b.id && a.fade == b.fade;
  for (int k = 0; k < kAricAxes; ++k)
    same = same && sameSpectrum(a.G1[k], b.G1[k]) && sameSpectrum(a.G2[k], b.G2[k]) &&
           sameSpectrum(a.Grot1[k], b.Grot1[k]) && sameSpectrum(a.Grot2[k], b.Grot2[k]);
  return same;
}
template <class P, class Same>
bool sameTemporal(const TemporalRecord<P>& a, const TemporalRecord<P>& b, Same same) {
  return a.n_s == b.n_s && a.n_e == b.n_e && sameBits(&a.t_s, &b.t_s, 8) && sameBits(&a.t_m, &b.t_m, 8) &&
         sameBits(&a.t_e, &b.t_e, 8) && same(a.r_s, b.r_s) && same(a.r_m, b.r_m) && same(a.r_e, b.r_e) &&
         a.open == b.open && a.model_ok == b.model_ok && a.id == b.id;
}
void expectSameImage(const Image& a, const Image& b, const std::string& what) {
  ASSERT_EQ(a.pixels.size(), b.pixels.size()) << what;
  for (size_t i = 0; i < a.pixels.size(); ++i) ASSERT_TRUE(sameSpectrum(a.pixels[i], b.pixels[i])) << what << " pixel " << i;
}

CacheParams mediaParams() {
  CacheParams p;
  p.record_samples = 24;
  return p;
}
RenderSettings mediaSettings(float time = 0) {
  RenderSettings rs;
  rs.spp = 1;
  rs.seed = 5;
  rs.threads = 2;
  rs.time = time;
  return rs;
}

// `--method aric` on a room with static haze: surface and volume ARIC records in one state.
struct Haze {
  Scene scene = smokevis::testing::mediumRoomBlack(10, 0.45f, 0.5f, 0.5f);
  std::unique_ptr<RayTracer> tracer = std::make_unique<RayTracer>(scene);
  std::shared_ptr<CacheState> state = makeCacheState();
  Image image;
};
Haze& haze() {
  static Haze* h = [] {
    auto* h = new Haze;
    h->image = renderWithMethod("aric", h->scene, *h->tracer, h->scene.camera, mediaSettings(), mediaParams(),
                                h->state.get())
                   .image;
    return h;
  }();
  return *h;
}

// A study on smoke with three keyframes: spatio-temporal surface and volume records.
const std::vector<double> kStudyTimes = {0, 5, 10, 20};
struct Smoke {
  Scene scene = smokevis::testing::smokeRoomKeyframed(8, {0, 10, 20}, {0.15f, 0.3f, 0.45f});
  std::unique_ptr<RayTracer> tracer = std::make_unique<RayTracer>(scene);
  std::shared_ptr<CacheState> state = makeCacheState();
  std::vector<Image> frames;
};
std::vector<StudyInstant> studyInstants(const Scene& sc) {
  std::vector<StudyInstant> v;
  for (double t : kStudyTimes) v.push_back({t, sc.camera});
  return v;
}
// Build over the instants, then the frames; *built gets the build statistics.
std::vector<Image> runSmokeStudy(const Scene& sc, const RayTracer& tracer, CacheState* state,
                                 std::vector<nlohmann::json>* built = nullptr) {
  const auto in = studyInstants(sc);
  nlohmann::json summary;
  const auto b = buildSpatioTemporal(sc, tracer, in, mediaSettings(), mediaParams(), state, {}, &summary);
  if (built) *built = b;
  std::vector<Image> frames;
  for (const auto& i : in)
    frames.push_back(renderSpatioTemporal(sc, tracer, i, mediaSettings(float(i.time)), mediaParams(), state).image);
  return frames;
}
Smoke& smoke() {
  static Smoke* s = [] {
    auto* s = new Smoke;
    s->frames = runSmokeStudy(s->scene, *s->tracer, s->state.get());
    return s;
  }();
  return *s;
}

const SnapshotSection* sectionOf(const CacheSnapshot& s, const std::string& kind) {
  for (const auto& sec : s.sections)
    if (sec.kind == kind) return &sec;
  return nullptr;
}
// Where a keyed section's layout version is: after its u32-length-prefixed parameter key.
size_t layoutVersionAt(const std::string& payload) {
  const uint32_t key_len =
      uint8_t(payload[0]) | uint32_t(uint8_t(payload[1])) << 8 | uint32_t(uint8_t(payload[2])) << 16;
  return 4 + key_len;
}
}  // namespace

TEST(CacheSnapshot, VolumeRecordsRoundTripBitExactAndAreReusedByACopyOfTheScene) {
  Haze& h = haze();
  ASSERT_TRUE(h.state->volume && h.state->aric);
  ASSERT_GT(h.state->volume->records().size(), 0u);
  const CacheSnapshot snap = throughFile(serializeCacheState(*h.state, &h.scene, h.tracer.get()));
  ASSERT_NE(sectionOf(snap, "aric.volume"), nullptr);
  const std::string& vpayload = sectionOf(snap, "aric.volume")->payload;
  std::ostringstream address;
  address << static_cast<const void*>(&h.scene);
  EXPECT_EQ(vpayload.find(address.str()), std::string::npos) << "the stored key names the scene by its address";
  EXPECT_NE(vpayload.find("<scene>"), std::string::npos);

  // Restored into the same scene: every field, the parameters and the keys as they were.
  const auto same = deserializeCacheState(snap, "t.svcache", &h.scene, h.tracer.get());
  ASSERT_TRUE(same->volume);
  EXPECT_EQ(same->volume_key, h.state->volume_key);
  EXPECT_EQ(same->aric_key, h.state->aric_key);
  const auto& a = h.state->volume->records();
  const auto& b = same->volume->records();
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(sameVolume(a[i], b[i])) << "volume record " << i;
  const VolumeCacheParams &pa = h.state->volume->params(), &pb = same->volume->params();
  EXPECT_TRUE(pa.chi == pb.chi && pa.rho == pb.rho && pa.record_samples == pb.record_samples &&
              pa.direct_samples == pb.direct_samples && pa.time == pb.time && pa.seed == pb.seed && pa.zone == pb.zone);
  EXPECT_EQ(encodeSnapshot(serializeCacheState(*same, &h.scene, h.tracer.get())), encodeSnapshot(snap));

  // Restored into a copy of the scene (what a restarted daemon holds): the copy's next render finds
  // every record (none created) and gives the image the records were made with.
  const Scene copy = h.scene;
  const RayTracer copy_tracer(copy);
  const auto back = deserializeCacheState(snap, "t.svcache", &copy, &copy_tracer);
  const MethodResult r = renderWithMethod("aric", copy, copy_tracer, copy.camera, mediaSettings(), mediaParams(), back.get());
  EXPECT_EQ(r.stats["records_created"].get<int>(), 0) << r.stats.dump();
  EXPECT_EQ(r.stats["records_reused"].get<size_t>(), h.state->aric->records().size() + a.size());
  expectSameImage(h.image, r.image, "restored volume cache");

  // Without the scene the volume records cannot be restored: refused, naming the section.
  try {
    deserializeCacheState(snap, "t.svcache");
    ADD_FAILURE() << "volume records restored without their scene";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "t.svcache");
    EXPECT_NE(std::string(e.what()).find("aric.volume"), std::string::npos) << e.what();
  }
}

TEST(CacheSnapshot, SpatioTemporalRecordsRoundTripBitExactAndTheSameStudyReusesThem) {
  Smoke& s = smoke();
  ASSERT_TRUE(s.state->temporal);
  const SpatioTemporalAric& c = *s.state->temporal;
  ASSERT_GT(c.surfaceRecords(), 0u);
  ASSERT_GT(c.volumeRecords(), 0u);
  const CacheSnapshot snap = throughFile(serializeCacheState(*s.state, &s.scene, s.tracer.get()));
  ASSERT_NE(sectionOf(snap, "aric.spatiotemporal"), nullptr);

  const Scene copy = s.scene;
  const RayTracer copy_tracer(copy);
  const auto back = deserializeCacheState(snap, "t.svcache", &copy, &copy_tracer);
  ASSERT_TRUE(back->temporal);
  const SpatioTemporalAric& d = *back->temporal;
  EXPECT_EQ(d.axis().times(), c.axis().times());
  ASSERT_EQ(d.surfaceRecords(), c.surfaceRecords());
  ASSERT_EQ(d.volumeRecords(), c.volumeRecords());
  for (size_t i = 0; i < c.surfaceRecords(); ++i)
    EXPECT_TRUE(sameTemporal(c.surfaceRecord(i), d.surfaceRecord(i), sameSurface)) << "surface record " << i;
  for (size_t i = 0; i < c.volumeRecords(); ++i)
    EXPECT_TRUE(sameTemporal(c.volumeRecord(i), d.volumeRecord(i), sameVolume)) << "volume record " << i;
  // Re-serialised against the copy: the same bytes (keys, parameters, path, stream keys).
  EXPECT_EQ(encodeSnapshot(serializeCacheState(*back, &copy, &copy_tracer)), encodeSnapshot(snap));

  // The same study on the copy: every instant reuses the held records, none is created, and the
  // frames are those of the original cache (the restored records are the original's, bit for bit).
  std::vector<nlohmann::json> built;
  const std::vector<Image> frames = runSmokeStudy(copy, copy_tracer, back.get(), &built);
  ASSERT_EQ(built.size(), kStudyTimes.size());
  for (size_t i = 0; i < built.size(); ++i) {
    EXPECT_EQ(built[i]["records_created"].get<int>(), 0) << built[i].dump();
    EXPECT_GT(built[i]["records_reused"].get<int>(), 0) << built[i].dump();
  }
  EXPECT_EQ(back->temporal->surfaceRecords() + back->temporal->volumeRecords(), c.surfaceRecords() + c.volumeRecords());
  for (size_t i = 0; i < frames.size(); ++i) expectSameImage(s.frames[i], frames[i], "frame " + std::to_string(i));
}

// The spherical-zone baseline (CacheParams::volume_zone): the kind survives a snapshot in both
// sections, and the restored records serve the same kind only.
TEST(CacheSnapshot, VolumeZoneKindRoundTripsAndKeysTheRecords) {
  Haze& h = haze();
  CacheParams p = mediaParams();
  p.volume_zone = VolumeZone::SphereHarmonic;
  p.a = 0.5;  // the spheres' radius a R (fewer records than the default 0.2; stored with them)
  auto state = makeCacheState();
  const Image img = renderWithMethod("aric", h.scene, *h.tracer, h.scene.camera, mediaSettings(), p, state.get()).image;
  ASSERT_TRUE(state->volume);
  ASSERT_GT(state->volume->records().size(), 0u);
  const CacheSnapshot snap = throughFile(serializeCacheState(*state, &h.scene, h.tracer.get()));
  const Scene copy = h.scene;
  const RayTracer copy_tracer(copy);
  const auto back = deserializeCacheState(snap, "t.svcache", &copy, &copy_tracer);
  ASSERT_TRUE(back->volume);
  EXPECT_EQ(back->volume->params().zone, VolumeZone::SphereHarmonic);
  EXPECT_EQ(back->volume->params().sphere_a, 0.5f);
  EXPECT_NE(back->volume_key.find("zone=sphere-harmonic"), std::string::npos) << back->volume_key;
  const MethodResult same = renderWithMethod("aric", copy, copy_tracer, copy.camera, mediaSettings(), p, back.get());
  EXPECT_EQ(same.stats["records_created"].get<int>(), 0) << same.stats.dump();
  EXPECT_EQ(same.stats["volume_zone"], "sphere-harmonic");
  expectSameImage(img, same.image, "restored sphere-harmonic cache");
  p.volume_zone = VolumeZone::Adaptive;  // another kind: new records, none spherical
  const MethodResult other = renderWithMethod("aric", copy, copy_tracer, copy.camera, mediaSettings(), p, back.get());
  EXPECT_GT(other.stats["volume_records_created"].get<int>(), 0) << other.stats.dump();
  for (const VolumeRecord& R : back->volume->records()) ASSERT_FALSE(R.spherical);

  // Spatio-temporal (layout 2 stores CacheParams::volume_zone): the restored cache renders its
  // instants with the kind it was built with.
  const Scene& sc = smoke().scene;
  const RayTracer& tracer = *smoke().tracer;
  CacheParams q = mediaParams();
  q.volume_zone = VolumeZone::SphereMin;
  q.a = 0.5;
  auto st = makeCacheState();
  const std::vector<StudyInstant> in = {{0, sc.camera}, {10, sc.camera}};
  buildSpatioTemporal(sc, tracer, in, mediaSettings(), q, st.get(), {}, nullptr);
  const CacheSnapshot tsnap = throughFile(serializeCacheState(*st, &sc, &tracer));
  const auto tback = deserializeCacheState(tsnap, "t.svcache", &sc, &tracer);
  const MethodResult f = renderSpatioTemporal(sc, tracer, in[1], mediaSettings(10), q, tback.get());
  EXPECT_EQ(f.stats["volume_zone"], "sphere-min") << f.stats.dump();
  EXPECT_GT(f.stats["volume_records"].get<int>(), 0) << f.stats.dump();
  EXPECT_EQ(encodeSnapshot(serializeCacheState(*tback, &sc, &tracer)), encodeSnapshot(tsnap));
}

// An aric.volume section of layout 1 (before VolumeCacheParams::sphere_a: four bytes less after
// render_step) is read with sphere_a = 1, the spherical radius it was made with; the records as they were.
TEST(CacheSnapshot, VolumeLayoutOneIsReadWithTheRadiusItWasMadeWith) {
  Haze& h = haze();
  CacheSnapshot old = serializeCacheState(*h.state, &h.scene, h.tracer.get());
  ASSERT_NE(sectionOf(old, "aric.volume"), nullptr);
  std::string& pl = const_cast<SnapshotSection*>(sectionOf(old, "aric.volume"))->payload;
  const size_t ver = layoutVersionAt(pl);
  ASSERT_EQ(uint8_t(pl[ver]), 2u);
  const size_t sphere_a = ver + 4 + 5 * 4 + 7 * 4 + 4;  // version, 5 floats, 7 ints, render_step
  float a = 0;
  std::memcpy(&a, &pl[sphere_a], 4);
  ASSERT_EQ(a, h.state->volume->params().sphere_a);
  pl[ver] = char(1);
  pl.erase(sphere_a, 4);
  const auto back = deserializeCacheState(old, "old.svcache", &h.scene, h.tracer.get());
  ASSERT_TRUE(back->volume);
  EXPECT_EQ(back->volume->params().sphere_a, 1.0f);
  EXPECT_EQ(back->volume->params().zone, h.state->volume->params().zone);
  const auto& ra = h.state->volume->records();
  const auto& rb = back->volume->records();
  ASSERT_EQ(ra.size(), rb.size());
  for (size_t i = 0; i < ra.size(); ++i) EXPECT_TRUE(sameVolume(ra[i], rb[i])) << "volume record " << i;
}

// A spatio-temporal section of layout 1 (before CacheParams::volume_zone: one byte less after
// grow_lifetimes; before RenderSettings::edge_spp: 4 bytes less after the render time) is read, as
// adaptive zones and automatic edge samples: re-serialised it is today's layout 3 of the same cache.
TEST(CacheSnapshot, SpatioTemporalLayoutOneIsReadAsAdaptive) {
  Smoke& s = smoke();
  const CacheSnapshot snap = serializeCacheState(*s.state, &s.scene, s.tracer.get());
  CacheSnapshot old = snap;
  ASSERT_NE(sectionOf(old, "aric.spatiotemporal"), nullptr);
  std::string& pl = const_cast<SnapshotSection*>(sectionOf(old, "aric.spatiotemporal"))->payload;
  const size_t ver = layoutVersionAt(pl);
  ASSERT_EQ(uint8_t(pl[ver]), 3u);
  // version u32, rho alpha rmin rmax (4 doubles), record_samples i32, a, chi (doubles), grow_lifetimes u8
  const size_t zone = ver + 4 + 32 + 4 + 8 + 8 + 1;
  ASSERT_EQ(uint8_t(pl[zone]), uint8_t(VolumeZone::Adaptive));
  // zone u8, records_png (u32 length + bytes), spp i32, seed u64, threads i32, time f32, edge_spp i32
  const uint32_t png_len = uint8_t(pl[zone + 1]) | uint32_t(uint8_t(pl[zone + 2])) << 8 |
                           uint32_t(uint8_t(pl[zone + 3])) << 16 | uint32_t(uint8_t(pl[zone + 4])) << 24;
  const size_t edge = zone + 1 + 4 + png_len + 4 + 8 + 4 + 4;
  int32_t edge_spp = 0;
  std::memcpy(&edge_spp, &pl[edge], 4);
  ASSERT_EQ(edge_spp, -1);  // the fixture's (automatic), what layouts 1 and 2 read as
  pl[ver] = char(1);
  pl.erase(edge, 4);
  pl.erase(zone, 1);
  const auto back = deserializeCacheState(old, "old.svcache", &s.scene, s.tracer.get());
  ASSERT_TRUE(back->temporal);
  EXPECT_EQ(back->temporal->volumeRecords(), s.state->temporal->volumeRecords());
  EXPECT_EQ(encodeSnapshot(serializeCacheState(*back, &s.scene, s.tracer.get())), encodeSnapshot(snap));
}

TEST(CacheSnapshot, DamagedVolumeAndSpatioTemporalSectionsAreRefused) {
  Haze& h = haze();
  Smoke& s = smoke();
  struct Case {
    const Scene* scene;
    const RayTracer* tracer;
    CacheSnapshot snap;
    std::string kind;
  };
  std::vector<Case> cases = {
      {&h.scene, h.tracer.get(), serializeCacheState(*h.state, &h.scene, h.tracer.get()), "aric.volume"},
      {&s.scene, s.tracer.get(), serializeCacheState(*s.state, &s.scene, s.tracer.get()), "aric.spatiotemporal"}};
  for (const Case& c : cases) {
    size_t idx = c.snap.sections.size();
    for (size_t i = 0; i < c.snap.sections.size(); ++i)
      if (c.snap.sections[i].kind == c.kind) idx = i;
    ASSERT_LT(idx, c.snap.sections.size()) << c.kind;
    const std::string& payload = c.snap.sections[idx].payload;
    auto refused = [&](const std::string& bad, const std::string& what) {
      CacheSnapshot d = c.snap;
      d.sections[idx].payload = bad;
      try {
        deserializeCacheState(d, "t.svcache", c.scene, c.tracer);
        ADD_FAILURE() << c.kind << ": " << what << " accepted";
      } catch (const InputError& e) {
        EXPECT_EQ(e.file(), "t.svcache");
        EXPECT_NE(std::string(e.what()).find("sections/" + c.kind), std::string::npos) << what << ": " << e.what();
      }
    };
    for (size_t n : {size_t(0), size_t(3), size_t(60), size_t(200), payload.size() / 3, payload.size() / 2,
                     payload.size() - 1})
      refused(payload.substr(0, n), "truncated to " + std::to_string(n) + " bytes");
    refused(payload + "x", "trailing byte");
    // A NaN over the last record's id-preceding float (its relative error / E_stderr), and over
    // the middle of the payload (somewhere in a record's spectra), must not be accepted silently.
    const uint32_t qnan = 0x7fc00000u;
    std::string nan = payload;
    const size_t tail = c.kind == "aric.volume" ? 8 : 8 + 2 + 4 + 4 + 4;  // phi_stderr_rel, id (+ flags, id, key)
    std::memcpy(&nan[payload.size() - tail], &qnan, 4);
    refused(nan, "NaN in the last record");
    // The layout version just after the key.
    std::string ver = payload;
    ver[layoutVersionAt(ver)] = char(99);
    refused(ver, "unknown layout version");
  }
}

TEST(CacheSnapshot, OldVersionSnapshotIsRefusedNamingTheFileAndTheVersion) {
  Haze& h = haze();
  CacheSnapshot old = serializeCacheState(*h.state, &h.scene, h.tracer.get());
  old.meta["payload_version"] = 1;  // what smokevisd wrote before volume / spatio-temporal sections
  old = decodeSnapshot(encodeSnapshot(old), "scene/old.svcache");
  try {
    deserializeCacheState(old, "scene/old.svcache", &h.scene, h.tracer.get());
    FAIL() << "an old-version snapshot was accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.file(), "scene/old.svcache");
    EXPECT_NE(msg.find("scene/old.svcache"), std::string::npos) << msg;
    EXPECT_NE(msg.find("format 1"), std::string::npos) << msg;
    EXPECT_NE(msg.find("older"), std::string::npos) << msg;
  }
}
