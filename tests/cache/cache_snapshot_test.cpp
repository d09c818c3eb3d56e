// Record sections of cache snapshots (cache/cache_snapshot.h): ARIC and Ward records round-trip
// bit-exactly through the snapshot file format, a restored state renders the same image as the
// original and keeps being reused, and damaged sections are refused with InputError.
#include "cache/cache_snapshot.h"

#include <gtest/gtest.h>

#include <cstring>
#include <map>

#include "cache/cache_state.h"
#include "cache/render_methods.h"
#include "cache/snapshot.h"
#include "core/error.h"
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
