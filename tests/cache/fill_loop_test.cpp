// deterministicFill (cache/fill_loop.h): the records kept depend on the batch order only, not on
// the thread count (and so not on the chunk size that follows it), and on one thread no record is
// made only to be thrown away.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <vector>

#include "cache/fill_loop.h"

using namespace smokevis;

namespace {
// A 1-D cache: a record at x covers [x - r(x), x + r(x)], r varying with x so that zones overlap
// unevenly; candidates are 2000 points of [0, 100).
struct Interval {
  float x = 0, r = 0;
};
float radiusAt(float x) { return 0.3f + 0.25f * std::sin(0.7f * x) + 0.2f * std::sin(3.1f * x); }

struct FillRun {
  std::vector<Interval> kept;
  FillStats st;
  int makes = 0;
};

FillRun fillWith(int threads) {
  std::vector<std::vector<uint32_t>> batches;
  for (int b = 0; b < 4; ++b) {  // interleaved batches, as coarseToFineBatches makes them
    std::vector<uint32_t> v;
    for (uint32_t i = uint32_t(b); i < 2000; i += 4) v.push_back(i);
    batches.push_back(v);
  }
  auto pos = [](uint32_t i) { return 0.05f * float((i * 7919u) % 2000u); };  // scattered over [0, 100)
  FillRun run;
  std::atomic<int> makes{0};
  auto covered = [&](uint32_t i) {
    for (const Interval& z : run.kept)
      if (std::fabs(pos(i) - z.x) <= z.r) return true;
    return false;
  };
  tbb::task_arena arena(threads);
  run.st = deterministicFill<Interval>(
      batches, [&](uint32_t i) { return !covered(i); },
      [&](uint32_t i, Interval* z) {
        ++makes;
        z->x = pos(i);
        z->r = radiusAt(z->x);
        return i % 97 != 13;  // some records are refused, as non-finite ones would be
      },
      [&](uint32_t i) { return !covered(i); }, [&](Interval z) { run.kept.push_back(z); }, &arena);
  run.makes = makes.load();
  return run;
}
}  // namespace

TEST(DeterministicFill, SameRecordsWhateverTheThreadCount) {
  const FillRun one = fillWith(1);
  ASSERT_GT(one.kept.size(), 50u);
  for (int threads : {2, 3, 8}) {
    const FillRun many = fillWith(threads);
    ASSERT_EQ(many.kept.size(), one.kept.size()) << threads << " threads";
    for (size_t i = 0; i < one.kept.size(); ++i) {
      EXPECT_EQ(many.kept[i].x, one.kept[i].x) << "record " << i << ", " << threads << " threads";
      EXPECT_EQ(many.kept[i].r, one.kept[i].r) << "record " << i << ", " << threads << " threads";
    }
    EXPECT_EQ(many.st.inserted, one.st.inserted);
    EXPECT_EQ(uint64_t(many.makes), many.st.computed);
    EXPECT_GE(many.st.computed, one.st.computed);
  }
}

TEST(DeterministicFill, OneThreadWastesNoMake) {
  const FillRun one = fillWith(1);
  EXPECT_EQ(uint64_t(one.makes), one.st.computed);
  // every record made is kept or refused: none is made and then found covered
  EXPECT_EQ(one.st.computed, one.st.inserted + one.st.rejected);
  EXPECT_GT(one.st.rejected, 0u);
  // the zones overlap: made all at once per batch, many records would be covered by the time they
  // are inserted (this is what the chunks save)
  const FillRun wide = fillWith(8);
  EXPECT_GT(wide.st.computed, wide.st.inserted + wide.st.rejected);
}
