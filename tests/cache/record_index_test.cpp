#include "cache/record_index.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <random>
#include <set>

using namespace smokevis;

TEST(RecordIndex, PointQueriesMatchBruteForce) {
  Bounds3 world;
  world.expand({0, 0, 0});
  world.expand({10, 5, 3});
  RecordIndex idx(world, 8);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> U(0, 1);
  std::vector<Bounds3> boxes;
  for (int i = 0; i < 3000; ++i) {
    const Vec3 c{U(rng) * 10, U(rng) * 5, U(rng) * 3};
    const float r = 0.02f + 0.5f * U(rng) * U(rng) * U(rng);
    Bounds3 b;
    b.lo = c - Vec3{r, r, r * 0.2f};
    b.hi = c + Vec3{r, r, r * 0.2f};
    boxes.push_back(b);
    idx.insert(uint32_t(i), b);
  }
  // A few items sticking out of the world go to the overflow list.
  Bounds3 big;
  big.lo = {-1, -1, -1};
  big.hi = {2, 2, 2};
  boxes.push_back(big);
  idx.insert(uint32_t(boxes.size() - 1), big);
  EXPECT_EQ(idx.size(), boxes.size());
  for (int q = 0; q < 2000; ++q) {
    const Vec3 p{U(rng) * 10, U(rng) * 5, U(rng) * 3};
    std::set<uint32_t> want, got;
    for (uint32_t i = 0; i < boxes.size(); ++i)
      if (boxes[i].contains(p)) want.insert(i);
    std::vector<uint32_t> seen;
    idx.forEachContaining(p, [&](uint32_t id) { seen.push_back(id); });
    got.insert(seen.begin(), seen.end());
    EXPECT_EQ(got.size(), seen.size()) << "an item was reported twice";
    EXPECT_EQ(want, got);
    EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end())) << "visits must be in id order (the caches' sums)";
  }
  Bounds3 q;
  q.lo = {2, 1, 1};
  q.hi = {3, 2, 1.5f};
  std::vector<uint32_t> want;
  for (uint32_t i = 0; i < boxes.size(); ++i)
    if (boxes[i].lo.x <= q.hi.x && boxes[i].hi.x >= q.lo.x && boxes[i].lo.y <= q.hi.y && boxes[i].hi.y >= q.lo.y &&
        boxes[i].lo.z <= q.hi.z && boxes[i].hi.z >= q.lo.z)
      want.push_back(i);
  EXPECT_EQ(idx.overlapping(q), want);
  // The append form with the caller's buffers, reused across queries: keeps what out held, and
  // sorted and made unique, the appended ids are the same.
  std::vector<uint32_t> out{12345u};
  std::vector<int> stack;
  idx.appendOverlapping(q, &out, &stack);
  idx.appendOverlapping(q, &out, &stack);
  ASSERT_FALSE(out.empty());
  EXPECT_EQ(out[0], 12345u);
  std::sort(out.begin() + 1, out.end());
  out.erase(std::unique(out.begin() + 1, out.end()), out.end());
  EXPECT_EQ(std::vector<uint32_t>(out.begin() + 1, out.end()), want);
}

// The caches pad the world box by the largest zone on every side, so the scene, and every record,
// sits in the corner of each first-level octant next to the world's centre. The leaves there must
// still split (the first index kept one leaf of ~108 boxes per octant on the office bench scene,
// since all its boxes went to one child). Queries stay exact.
TEST(RecordIndex, BoxesGatheredInACornerOfTheWorldStillSplit) {
  Bounds3 world;
  world.expand({-20, -20, -20});
  world.expand({20, 20, 20});
  RecordIndex idx(world, 8);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> U(0, 1);
  std::vector<Bounds3> boxes;
  for (int i = 0; i < 800; ++i) {  // a 4 x 2 x 3 m "room" just above the centre: one octant's corner
    const Vec3 c{U(rng) * 4, U(rng) * 2, U(rng) * 3};
    const float r = 0.05f + 0.3f * U(rng);
    Bounds3 b;
    b.lo = c - Vec3{r, r * 0.1f, r};
    b.hi = c + Vec3{r, r * 0.1f, r};
    boxes.push_back(b);
    idx.insert(uint32_t(i), b);
  }
  double tested = 0, containing = 0;
  const int nq = 2000;
  for (int q = 0; q < nq; ++q) {
    const Vec3 p{U(rng) * 4, U(rng) * 2, U(rng) * 3};
    std::vector<uint32_t> want, got;
    for (uint32_t i = 0; i < boxes.size(); ++i)
      if (boxes[i].contains(p)) want.push_back(i);
    idx.forEachContaining(p, [&](uint32_t id) { got.push_back(id); });
    EXPECT_EQ(want, got);
    tested += double(idx.boxesTestedAt(p));
    containing += double(want.size());
  }
  // Unsplit, a query would test all 800. Split, about the boxes of the point's own neighbourhood.
  EXPECT_LT(tested / nq, 60.0) << "boxes tested per query (" << containing / nq << " contain the point)";
  EXPECT_LE(idx.references(), 8 * boxes.size());
}

// Large zones among many small ones (Ward spheres by open floor next to records on a bookshelf's
// books): the small ones make fine leaves; a large box must not be copied into every fine leaf it
// overlaps (that cost gigabytes for ~3 000 MDIC records in a furnished office). Queries stay exact.
TEST(RecordIndex, LargeBoxesAmongSmallOnesAreNotReplicatedThroughTheirVolume) {
  Bounds3 world;
  world.expand({0, 0, 0});
  world.expand({10, 10, 10});
  RecordIndex idx(world, 8);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> U(0, 1);
  std::vector<Bounds3> boxes;
  auto add = [&](const Vec3& c, float r) {
    Bounds3 b;
    b.lo = c - Vec3{r, r, r};
    b.hi = c + Vec3{r, r, r};
    idx.insert(uint32_t(boxes.size()), b);
    boxes.push_back(b);
  };
  // 4 000 small boxes along a wall (the plane z = 5), 200 large ones across it.
  for (int i = 0; i < 4000; ++i) add({10 * U(rng), 10 * U(rng), 5 + 0.1f * U(rng)}, 0.01f + 0.02f * U(rng));
  for (int i = 0; i < 200; ++i) add({3 + 4 * U(rng), 3 + 4 * U(rng), 3 + 4 * U(rng)}, 2 + U(rng));
  // Copied into every leaf they overlap, the large boxes sat in each fine leaf along the wall: 965
  // references per item here (177 MB). Stored at their own size's level: at most 8 per box.
  EXPECT_LE(idx.references(), 8 * boxes.size()) << idx.nodeCount() << " nodes";
  EXPECT_LT(idx.memoryBytes(), size_t(4) << 20);
  for (int q = 0; q < 3000; ++q) {
    const Vec3 p = q % 2 ? Vec3{10 * U(rng), 10 * U(rng), 5 + 0.1f * U(rng)} : Vec3{10 * U(rng), 10 * U(rng), 10 * U(rng)};
    std::vector<uint32_t> want, seen;
    for (uint32_t i = 0; i < boxes.size(); ++i)
      if (boxes[i].contains(p)) want.push_back(i);
    idx.forEachContaining(p, [&](uint32_t id) { seen.push_back(id); });
    ASSERT_EQ(want, seen) << "at query " << q;
  }
}

// More boxes at one point than the query's local buffer holds (64), inserted in decreasing id
// order: all visited, once, in increasing id order; the yes/no query finds the one asked for.
TEST(RecordIndex, ManyBoxesAtAPointAreVisitedInIdOrderWhateverTheInsertionOrder) {
  Bounds3 world;
  world.expand({0, 0, 0});
  world.expand({1, 1, 1});
  RecordIndex idx(world, 4);
  for (int i = 199; i >= 0; --i) {
    const float r = 0.01f + 0.002f * float(i);
    Bounds3 b;
    b.lo = Vec3{0.5f - r, 0.5f - r, 0.5f - r};
    b.hi = Vec3{0.5f + r, 0.5f + r, 0.5f + r};
    idx.insert(uint32_t(i), b);
  }
  std::vector<uint32_t> seen;
  idx.forEachContaining({0.5f, 0.5f, 0.5f}, [&](uint32_t id) { seen.push_back(id); });
  ASSERT_EQ(seen.size(), 200u);
  for (uint32_t i = 0; i < 200; ++i) EXPECT_EQ(seen[i], i);
  EXPECT_TRUE(idx.anyContaining({0.5f, 0.5f, 0.5f}, [](uint32_t id) { return id == 150; }));
  EXPECT_FALSE(idx.anyContaining({0.5f, 0.5f, 0.5f}, [](uint32_t id) { return id > 500; }));
  EXPECT_FALSE(idx.anyContaining({0.02f, 0.02f, 0.02f}, [](uint32_t) { return true; }));
}

TEST(RecordIndex, UpdateShrinksAnItem) {
  Bounds3 world;
  world.expand({0, 0, 0});
  world.expand({1, 1, 1});
  RecordIndex idx(world, 2);
  for (int i = 0; i < 20; ++i) {
    Bounds3 b;
    b.lo = {0.05f * i, 0.4f, 0.4f};
    b.hi = {0.05f * i + 0.1f, 0.6f, 0.6f};
    idx.insert(uint32_t(i), b);
  }
  Bounds3 old_b, new_b;
  old_b.lo = {0.5f, 0.4f, 0.4f};
  old_b.hi = {0.6f, 0.6f, 0.6f};
  new_b.lo = {0.5f, 0.49f, 0.49f};
  new_b.hi = {0.51f, 0.51f, 0.51f};
  idx.update(10, old_b, new_b);
  int hits = 0;
  idx.forEachContaining({0.58f, 0.5f, 0.5f}, [&](uint32_t id) { hits += id == 10; });
  EXPECT_EQ(hits, 0);
  idx.forEachContaining({0.505f, 0.5f, 0.5f}, [&](uint32_t id) { hits += id == 10; });
  EXPECT_EQ(hits, 1);
  EXPECT_EQ(idx.size(), 20u);
}
