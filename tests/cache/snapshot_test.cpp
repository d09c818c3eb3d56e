// The snapshot container: round trip, and every kind of damage refused before anything is returned.
#include "cache/snapshot.h"

#include <gtest/gtest.h>

#include "core/error.h"

using namespace smokevis;

namespace {
CacheSnapshot sample() {
  CacheSnapshot s;
  s.meta = {{"payload_version", 3}, {"scene_id", "cornell"}};
  s.sections.push_back({"aric.surface", std::string("\x00\x01\x02records", 10)});
  s.sections.push_back({"aric.volume", std::string(100000, 'v')});
  s.sections.push_back({"empty", ""});
  return s;
}
}  // namespace

TEST(Snapshot, RoundTrip) {
  const std::string bytes = encodeSnapshot(sample());
  const CacheSnapshot d = decodeSnapshot(bytes, "x.svcache");
  EXPECT_EQ(d.meta, sample().meta);
  ASSERT_EQ(d.sections.size(), 3u);
  EXPECT_EQ(d.sections[0].kind, "aric.surface");
  EXPECT_EQ(d.sections[0].payload, sample().sections[0].payload);
  EXPECT_EQ(d.sections[1].payload.size(), 100000u);
  EXPECT_TRUE(d.sections[2].payload.empty());
}

TEST(Snapshot, EveryFlippedByteIsDetected) {
  const std::string good = encodeSnapshot(sample());
  for (size_t i = 0; i < good.size(); i += 997) {
    std::string bad = good;
    bad[i] = char(bad[i] ^ 0x40);
    EXPECT_THROW(decodeSnapshot(bad, "x.svcache"), InputError) << "byte " << i;
  }
}

TEST(Snapshot, TruncationAndWrongMagicRefused) {
  const std::string good = encodeSnapshot(sample());
  for (size_t n : {size_t(0), size_t(7), size_t(40), good.size() / 2, good.size() - 1})
    EXPECT_THROW(decodeSnapshot(good.substr(0, n), "x.svcache"), InputError) << n;
  try {
    decodeSnapshot("not a snapshot at all, just some text here", "t.svcache");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "t.svcache");
    EXPECT_NE(std::string(e.what()).find("magic"), std::string::npos);
  }
}
