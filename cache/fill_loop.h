#pragma once
// Deterministic parallel cache filling, shared by every record kind (ARIC surface, Ward baselines,
// volume and spatio-temporal records). Candidates (pixels, sensors, camera-ray segments...) come in
// batches; for each batch:
//   1. parallel:   need[i] = needs(candidate i)            (const reads of the cache)
//   2. parallel:   ok[i]   = make(candidate i, &record i)  for the needed ones (the expensive part)
//   3. sequential, in candidate order:  if ok[i] && stillNeeded(candidate i) -> insert(record i)
// Step 3 drops a record whose candidate got covered by one inserted earlier in the same batch, so
// the result depends only on the batch order, never on the thread count or timing.
//
// coarseToFineBatches() orders the pixels of an image in passes of decreasing stride (16, 8, 4, 2,
// 1), each pass split into 4 interleaved sub-batches (a 2x2 checkerboard of its grid), so
// candidates of one batch are at least 2 strides apart and rarely duplicate each other's records.
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace smokevis {

std::vector<std::vector<uint32_t>> coarseToFineBatches(int width, int height, int coarsest_stride = 16);

struct FillStats {
  uint64_t candidates = 0;  // candidates checked
  uint64_t computed = 0;    // records computed
  uint64_t inserted = 0;    // records kept
  uint64_t rejected = 0;    // records refused by make() (e.g. non-finite)
};

// Cand: candidate handle (e.g. uint32_t pixel); Rec: record type (default-constructible, movable).
// `arena` may be null (then the current arena is used).
template <class Rec, class Cand, class NeedFn, class MakeFn, class StillFn, class InsertFn>
FillStats deterministicFill(const std::vector<std::vector<Cand>>& batches, NeedFn&& needs, MakeFn&& make,
                            StillFn&& still_needed, InsertFn&& insert, tbb::task_arena* arena = nullptr,
                            const std::function<bool(double)>& progress = {}) {
  FillStats st;
  size_t total = 0, done = 0;
  for (const auto& b : batches) total += b.size();
  std::vector<uint8_t> need;
  std::vector<uint8_t> ok;
  std::vector<Rec> recs;
  std::vector<uint32_t> todo;
  auto run = [&](auto&& body) {
    if (arena)
      arena->execute(body);
    else
      body();
  };
  for (const auto& batch : batches) {
    const size_t n = batch.size();
    need.assign(n, 0);
    run([&] {
      tbb::parallel_for(size_t(0), n, [&](size_t i) { need[i] = needs(batch[i]) ? 1 : 0; });
    });
    todo.clear();
    for (size_t i = 0; i < n; ++i)
      if (need[i]) todo.push_back(uint32_t(i));
    recs.clear();
    recs.resize(todo.size());
    ok.assign(todo.size(), 0);
    run([&] {
      tbb::parallel_for(size_t(0), todo.size(), [&](size_t j) { ok[j] = make(batch[todo[j]], &recs[j]) ? 1 : 0; });
    });
    for (size_t j = 0; j < todo.size(); ++j) {
      if (!ok[j]) {
        ++st.rejected;
        continue;
      }
      if (!still_needed(batch[todo[j]])) continue;
      insert(std::move(recs[j]));
      ++st.inserted;
    }
    st.candidates += n;
    st.computed += todo.size();
    done += n;
    if (progress && total && !progress(double(done) / double(total))) break;
  }
  return st;
}

}  // namespace smokevis
