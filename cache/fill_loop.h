#pragma once
// Deterministic parallel cache filling, shared by every record kind (ARIC surface, Ward baselines,
// volume and spatio-temporal records). Candidates (pixels, sensors, camera-ray segments...) come in
// batches; for each batch:
//   1. parallel:   need[i] = needs(candidate i)            (const reads of the cache)
//   2. parallel:   ok[i]   = make(candidate i, &record i)  for the needed ones (the expensive part)
//   3. sequential, in candidate order:  if ok[i] && stillNeeded(candidate i) -> insert(record i)
// Step 3 drops a record whose candidate got covered by one inserted earlier in the same batch, so
// the result depends only on the batch order, never on the thread count or timing. Steps 2-3 run
// over the needed candidates in chunks, and a chunk's candidates already covered by the records
// of earlier chunks are not made at all: the same records, fewer makes thrown away.
//
// coarseToFineBatches() orders the pixels of an image in passes of decreasing stride (16, 8, 4, 2,
// 1), each pass split into 4 interleaved sub-batches (a 2x2 checkerboard of its grid), so
// candidates of one batch are at least 2 strides apart and rarely duplicate each other's records.
#include <algorithm>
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

// Candidates made at once in steps 2-3 (deterministicFill): 1 on one thread (no make is wasted),
// 8 per thread otherwise. The records kept do not depend on it, only the makes wasted.
inline size_t fillChunkSize(tbb::task_arena* arena) {
  const int conc = arena ? arena->max_concurrency() : tbb::this_task_arena::max_concurrency();
  return conc <= 1 ? 1 : size_t(8) * size_t(conc);
}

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
    // Steps 2-3 in chunks of the todo list: before a chunk is made, its candidates that the records
    // inserted from earlier chunks already cover are dropped unmade (step 3 would drop them made).
    // `covered` only grows with inserts, so the records kept are the same whatever the chunk size
    // (one chunk for the whole batch included): the chunks only save the makes step 3 would throw
    // away. One candidate at a time on one thread; 8 per thread otherwise, to keep them busy.
    const size_t chunk = fillChunkSize(arena);
    recs.clear();
    recs.resize(std::min(chunk, todo.size()));
    ok.resize(recs.size());
    std::vector<uint32_t> make_now;
    for (size_t c0 = 0; c0 < todo.size(); c0 += chunk) {
      const size_t c1 = std::min(todo.size(), c0 + chunk);
      make_now.clear();
      for (size_t j = c0; j < c1; ++j)
        if (c0 == 0 || still_needed(batch[todo[j]])) make_now.push_back(uint32_t(j - c0));
      std::fill(ok.begin(), ok.end(), uint8_t(0));
      run([&] {
        tbb::parallel_for(size_t(0), make_now.size(), [&](size_t m) {
          const size_t k = make_now[m];
          recs[k] = Rec{};
          ok[k] = make(batch[todo[c0 + k]], &recs[k]) ? 1 : 0;
        });
      });
      st.computed += make_now.size();
      // A candidate checked before this chunk is checked again only once the chunk has inserted a
      // record (before that the cache is the one the check saw); the first chunk's were not.
      bool inserted = false;
      for (const uint32_t k : make_now) {
        if (!ok[k]) {
          ++st.rejected;
          continue;
        }
        if ((c0 == 0 || inserted) && !still_needed(batch[todo[c0 + k]])) continue;
        insert(std::move(recs[k]));
        ++st.inserted;
        inserted = true;
      }
    }
    st.candidates += n;
    done += n;
    if (progress && total && !progress(double(done) / double(total))) break;
  }
  return st;
}

}  // namespace smokevis
