#pragma once
// The spatio-temporal cache (METHOD.md 4.2-4.5): spatio-temporal records (cache/temporal_record.h)
// of any payload in a uniform hash grid, filled and used in two chronological passes:
//  * build (pass 1): for every instant t (keyframes and intermediate instants, in time order) and
//    every point P needing a value at t (in the caller's order), if no record is FULLY valid at
//    (P, t) (w_f(t) = 1 and P inside the zone interpolated at t), a record is created at P with
//    T_start = T_n (t in [T_n, T_{n+1})), lifetime adapted to visibility and photometry;
//  * render (pass 2): snapshot(t) forms every record alive at t (w_f > 0) at time t once (quadratic
//    temporal model); lookup(P) = sum w_f w_R v_R / sum w_f w_R over the records whose zone holds P.
// Incremental use (the daemon keeps the cache between jobs): appendKeyframe(T) extends the open
// records (lifetime clipped by the old last keyframe) one step at a time where the visibility and
// photometric tests still pass; a following build() over the new instants only creates records
// where nothing valid covers a point. A new camera path over known keyframes is one more build()
// with its points: it creates records only where the new views see uncovered regions.
//
// The Policy (what a record is, for this scene and observer) provides, all const and deterministic,
// a type Value (what lookups return: Spectrum, float...; V(), +=, * float) and
//   P      evaluate(const Vec3& x, double t)                 a primary record at x, time t
//   Vec3   position(const P& r)                              x_R
//   bool   visible(const P& r_start, double t)               potentially visible to the observer at t
//   double error(const P& predicted, const P& direct)        relative (photometric) error
//   bool   contribution(const P& r, const Vec3& x, float* w, V* w_times_value)  zone test at x
//   Bounds3 bounds(const P& r)                               box around the zone
//   bool   isFinite(const P& r)                              no NaN/Inf (rejected records are counted)
// evaluate() may run in parallel (TBB) inside; the cache itself creates records in a fixed order,
// so results do not depend on the thread count.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <deque>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "cache/temporal_record.h"
#include "core/vecmath.h"

namespace smokevis {

struct SpatioTemporalStats {
  uint64_t records_created = 0;   // new records
  uint64_t records_reused = 0;    // records that existed before this call and covered a point
  uint64_t records_extended = 0;  // open records whose lifetime a new keyframe lengthened
  uint64_t records_closed = 0;    // open records a new keyframe could not extend
  uint64_t evaluations = 0;       // primary-record evaluations
  uint64_t shortened_visibility = 0, shortened_photometry = 0;  // keyframe steps cut
  uint64_t queries = 0;           // points tested in build
  uint64_t nonfinite_rejected = 0;
  std::vector<double> instant_seconds;  // build time per instant (not used by tests)
  void add(const SpatioTemporalStats& o);
  nlohmann::json toJson() const;
};

struct SpatioTemporalParams {
  LifetimeParams lifetime;
  float cell_size = 1.0f;  // hash-grid cell (m); about the typical zone radius
};

template <class P>
class SpatioTemporalCache {
 public:
  struct Snapshot {
    double t = 0;
    std::vector<int32_t> slot_of;   // record id -> slot, -1 if not alive at t
    std::vector<uint32_t> ids;      // slot -> id
    std::vector<float> fade;        // w_f(t)
    std::vector<const P*> at;       // payload at t (points into records or storage)
    std::deque<P> storage;
  };

  SpatioTemporalCache(TimeAxis axis, SpatioTemporalParams params) : axis_(std::move(axis)), params_(params) {
    if (!(params_.cell_size > 0)) params_.cell_size = 1.0f;
  }
  const TimeAxis& axis() const { return axis_; }
  const SpatioTemporalParams& params() const { return params_; }
  size_t size() const { return records_.size(); }
  const TemporalRecord<P>& record(size_t i) const { return records_[i]; }

  // Pass 1 over `instants` (sorted here); points(t) -> std::vector<Vec3>.
  template <class Policy, class PointsFn>
  SpatioTemporalStats build(std::vector<double> instants, PointsFn&& points, const Policy& policy) {
    std::sort(instants.begin(), instants.end());
    SpatioTemporalStats st;
    const uint32_t first_new = uint32_t(records_.size());
    std::vector<uint8_t> used(records_.size(), 0);
    for (double t : instants) {
      const auto t0 = std::chrono::steady_clock::now();
      buildInstant(t, points(t), policy, first_new, used, st);
      st.instant_seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    for (uint8_t u : used) st.records_reused += u;
    return st;
  }

  // Appends keyframe T (after every known one) and extends the open records (in parallel; each
  // record's evaluations depend only on its position and times, so the result is deterministic).
  template <class Policy>
  SpatioTemporalStats appendKeyframe(double T, const Policy& policy) {
    axis_.append(T);
    SpatioTemporalStats st;
    std::vector<uint32_t> open;
    for (const auto& r : records_)
      if (r.open) open.push_back(r.id);
    std::vector<TemporalRecordCost> cost(open.size());
    std::vector<int> gained(open.size(), 0);
    std::vector<TemporalRecord<P>> trial(open.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, open.size()), [&](const tbb::blocked_range<size_t>& rg) {
      for (size_t i = rg.begin(); i != rg.end(); ++i) {
        trial[i] = records_[open[i]];
        const Vec3 x = policy.position(trial[i].r_s);
        gained[i] = extendTemporalRecord(axis_, trial[i], params_.lifetime,
                                         [&](double t) { return policy.evaluate(x, t); },
                                         [&](const P& r, double t) { return policy.visible(r, t); },
                                         [&](const P& a, const P& b) { return policy.error(a, b); }, &cost[i]);
      }
    });
    for (size_t i = 0; i < open.size(); ++i) {
      st.evaluations += cost[i].evaluations;
      st.shortened_visibility += cost[i].shortened_visibility;
      st.shortened_photometry += cost[i].shortened_photometry;
      TemporalRecord<P>& r = records_[open[i]];
      if (gained[i] > 0 && !(policy.isFinite(trial[i].r_m) && policy.isFinite(trial[i].r_e))) {
        ++st.nonfinite_rejected;
        r.open = false;
        ++st.records_closed;
        continue;
      }
      if (gained[i] > 0) ++st.records_extended;
      else ++st.records_closed;
      unindex(r);
      r = trial[i];
      index(r, policy);
    }
    return st;
  }

  // Pass 2: the records alive at t, formed at t.
  Snapshot snapshot(double t) const {
    Snapshot s;
    s.t = t;
    s.slot_of.assign(records_.size(), -1);
    for (const auto& r : records_) {
      const double f = r.fade(axis_, t);
      if (f > 0) {
        s.slot_of[r.id] = int32_t(s.ids.size());
        s.ids.push_back(r.id);
        s.fade.push_back(float(f));
      }
    }
    s.at.resize(s.ids.size(), nullptr);
    std::vector<size_t> need;  // slots whose payload must be formed
    const bool ex = params_.lifetime.extrapolate_fades;
    for (size_t i = 0; i < s.ids.size(); ++i) {
      const auto& r = records_[s.ids[i]];
      if (r.holds(t, ex)) s.at[i] = (r.isConstant() || t <= r.t_s) ? &r.r_s : &r.r_e;
      else need.push_back(i);
    }
    s.storage.resize(need.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, need.size()), [&](const tbb::blocked_range<size_t>& rg) {
      for (size_t j = rg.begin(); j != rg.end(); ++j) {
        s.storage[j] = records_[s.ids[need[j]]].at(t, ex);
        s.at[need[j]] = &s.storage[j];
      }
    });
    return s;
  }

  // Interpolated value at x from a snapshot; false if no record covers x. V needs V(), +=, * float.
  template <class V, class Policy>
  bool lookup(const Snapshot& s, const Vec3& x, const Policy& policy, V* value, int* count = nullptr) const {
    const auto it = cells_.find(cellKey(x));
    if (count) *count = 0;
    if (it == cells_.end()) return false;
    double wsum = 0;
    V acc{};
    for (uint32_t id : it->second) {
      const int32_t slot = id < s.slot_of.size() ? s.slot_of[id] : -1;
      if (slot < 0) continue;
      float w = 0;
      V wv{};
      if (!policy.contribution(*s.at[size_t(slot)], x, &w, &wv) || !(w > 0)) continue;
      const float f = s.fade[size_t(slot)];
      acc += wv * f;
      wsum += double(w) * f;
      if (count) ++*count;
    }
    if (!(wsum > 0)) return false;
    *value = acc * float(1.0 / wsum);
    return true;
  }

 private:
  uint64_t cellKey(const Vec3& p) const {
    auto q = [&](float v) { return uint64_t(int64_t(std::floor(v / params_.cell_size)) & 0x1fffff); };
    return q(p.x) | (q(p.y) << 21) | (q(p.z) << 42);
  }
  // Cells overlapped by the record's zone at any time of its life (the union of the three primary
  // zones, grown by 1/8 of its size around x_R for the overshoot of the quadratic).
  template <class Policy>
  Bounds3 lifeBounds(const TemporalRecord<P>& r, const Policy& policy) const {
    Bounds3 b = policy.bounds(r.r_s);
    b.expand(policy.bounds(r.r_m));
    b.expand(policy.bounds(r.r_e));
    const Vec3 d = b.diagonal() * 0.125f;
    b.lo = b.lo - d;
    b.hi = b.hi + d;
    return b;
  }
  template <class Policy>
  void index(TemporalRecord<P>& r, const Policy& policy) {
    const Bounds3 b = lifeBounds(r, policy);
    const float c = params_.cell_size;
    const int64_t x0 = int64_t(std::floor(b.lo.x / c)), x1 = int64_t(std::floor(b.hi.x / c));
    const int64_t y0 = int64_t(std::floor(b.lo.y / c)), y1 = int64_t(std::floor(b.hi.y / c));
    const int64_t z0 = int64_t(std::floor(b.lo.z / c)), z1 = int64_t(std::floor(b.hi.z / c));
    auto& keys = keys_of_[r.id];
    keys.clear();
    for (int64_t z = z0; z <= z1; ++z)
      for (int64_t y = y0; y <= y1; ++y)
        for (int64_t x = x0; x <= x1; ++x) {
          const uint64_t k = uint64_t(x & 0x1fffff) | (uint64_t(y & 0x1fffff) << 21) | (uint64_t(z & 0x1fffff) << 42);
          cells_[k].push_back(r.id);
          keys.push_back(k);
        }
  }
  void unindex(const TemporalRecord<P>& r) {
    auto& keys = keys_of_[r.id];
    for (uint64_t k : keys) {
      auto& v = cells_[k];
      v.erase(std::remove(v.begin(), v.end(), r.id), v.end());
    }
    keys.clear();
  }

  template <class Policy>
  void buildInstant(double t, const std::vector<Vec3>& pts, const Policy& policy, uint32_t first_new,
                    std::vector<uint8_t>& used, SpatioTemporalStats& st) {
    Snapshot s = snapshot(t);
    using V = typename Policy::Value;
    for (const Vec3& x : pts) {
      ++st.queries;
      bool covered = false;
      const auto it = cells_.find(cellKey(x));
      if (it != cells_.end())
        for (uint32_t id : it->second) {
          const int32_t slot = id < s.slot_of.size() ? s.slot_of[id] : -1;
          if (slot < 0 || s.fade[size_t(slot)] < 1.0f) continue;  // fully valid records only
          float w = 0;
          V wv{};
          if (policy.contribution(*s.at[size_t(slot)], x, &w, &wv) && w > 0) {
            covered = true;
            if (id < first_new) used[id] = 1;
          }
        }
      if (covered) continue;
      TemporalRecordCost cost;
      TemporalRecord<P> r = createTemporalRecord<P>(
          axis_, axis_.segmentOf(t), t, params_.lifetime, [&](double tt) { return policy.evaluate(x, tt); },
          [&](const P& rr, double tt) { return policy.visible(rr, tt); },
          [&](const P& a, const P& b) { return policy.error(a, b); }, &cost);
      st.evaluations += cost.evaluations;
      st.shortened_visibility += cost.shortened_visibility;
      st.shortened_photometry += cost.shortened_photometry;
      if (!(policy.isFinite(r.r_s) && policy.isFinite(r.r_m) && policy.isFinite(r.r_e))) {
        ++st.nonfinite_rejected;
        continue;
      }
      r.id = uint32_t(records_.size());
      records_.push_back(std::move(r));
      keys_of_.emplace_back();
      TemporalRecord<P>& rr = records_.back();
      index(rr, policy);
      ++st.records_created;
      // It covers x at t (created for it): add it to this instant's snapshot.
      s.slot_of.push_back(int32_t(s.ids.size()));
      s.ids.push_back(rr.id);
      s.fade.push_back(float(rr.fade(axis_, t)));
      s.storage.push_back(rr.at(t, params_.lifetime.extrapolate_fades));
      s.at.push_back(&s.storage.back());
    }
  }
  TimeAxis axis_;
  SpatioTemporalParams params_;
  std::deque<TemporalRecord<P>> records_;   // stable addresses (snapshots point into them)
  std::deque<std::vector<uint64_t>> keys_of_;
  std::unordered_map<uint64_t, std::vector<uint32_t>> cells_;
};

}  // namespace smokevis
