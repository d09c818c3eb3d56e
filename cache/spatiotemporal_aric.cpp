#include "cache/spatiotemporal_aric.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "cache/cache_common.h"
#include "cache/cache_state.h"
#include "core/error.h"
#include "core/sampler.h"

namespace smokevis {

namespace {
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Whether p projects inside the camera's image, grown by `margin` (fraction of the half-width).
bool inFrustum(const Camera& c, const Vec3& p, float margin) {
  const Frame f = Frame::fromZY(c.look_at - c.position, c.up);
  const Vec3 d = p - c.position;
  const float z = dot(d, f.z);
  if (!(z > 0)) return false;
  const float t = std::tan(0.5f * c.vfov_degrees * kPi / 180.0f);
  const float aspect = float(c.width) / float(c.height);
  const float sx = -dot(d, f.x) / (z * t * aspect), sy = dot(d, f.y) / (z * t);
  return std::fabs(sx) <= 1.0f + margin && std::fabs(sy) <= 1.0f + margin;
}

// A record's evaluations are deterministic in (position, streams, time): shortening a lifetime
// revisits keyframe times it has already evaluated (T_e of a shorter lifetime is a node or check
// instant of a longer one), so they are kept per record while its lifetime is decided. Exact: the
// memo returns what the evaluation would. e(t, value_only): value_only = the photometric checks'
// evaluation (the record's value without zone and gradients, cache/temporal_record.h checkValue);
// a node at an instant first met as a check is evaluated again in full.
// Carried primaries ([choice] docs/method.md "Carried primary records"; carry > 0): a full
// evaluation at t other than R_start's first evaluates the value only and, where it is within
// `carry` of R_start's, returns R_start carried to t (temporalCarry: that value, R_start's zone,
// its gradients scaled); only where the value moved more is the record evaluated in full. R_start
// is the first full evaluation (or the seed / reference given).
template <class P, class Eval>
class MemoEval {
 public:
  MemoEval(Eval e, uint64_t* evaluations, uint64_t* value_evaluations, double carry = 0, uint64_t* carried = nullptr)
      : e_(std::move(e)), n_(evaluations), nv_(value_evaluations), nc_(carried), carry_(carry) {}
  P operator()(double t) { return get(t, false); }
  P value(double t) { return get(t, true); }
  // An evaluation at t made elsewhere (the fill's R_start): counted, returned as eval(t) would be.
  void seed(double t, P p) {
    ++*n_;
    reference(t, p);
    memo_.push_back({t, true, std::move(p)});
  }
  // R_start of a record that exists (its extension): what carried primaries start from, not counted.
  void reference(double t, const P& p) {
    if (has_ref_) return;
    has_ref_ = true;
    t_ref_ = t;
    ref_ = p;
  }

 private:
  struct Entry {
    double t;
    bool full;
    P r;
  };
  Entry* find(double t) {
    Entry* hit = nullptr;
    for (auto& m : memo_)
      if (m.t == t) hit = &m;
    return hit;
  }
  void store(Entry e) {
    if (Entry* hit = find(e.t))
      *hit = std::move(e);  // a value-only entry, now a full one
    else
      memo_.push_back(std::move(e));
  }
  P get(double t, bool value_only) {
    if (const Entry* hit = find(t); hit && (hit->full || value_only)) return hit->r;
    if (!value_only && carry_ > 0 && has_ref_ && t != t_ref_) {
      P c;
      if (temporalCarry(ref_, get(t, true), carry_, &c)) {
        if (nc_) ++*nc_;
        store({t, true, c});
        return c;
      }
    }
    ++*(value_only ? nv_ : n_);
    Entry e{t, !value_only, e_(t, value_only)};
    if (!value_only) reference(t, e.r);
    store(e);
    return e.r;
  }
  Eval e_;
  uint64_t *n_, *nv_, *nc_;
  double carry_;
  bool has_ref_ = false;
  double t_ref_ = 0;
  P ref_{};
  std::vector<Entry> memo_;
};
template <class P, class Eval>
MemoEval<P, Eval> memoEval(Eval e, uint64_t* evaluations, uint64_t* value_evaluations, double carry = 0,
                           uint64_t* carried = nullptr) {
  return MemoEval<P, Eval>(std::move(e), evaluations, value_evaluations, carry, carried);
}

constexpr int kMaxBuildPasses = 4;  // fill passes per instant (build(): until nothing is created)
constexpr float kFrustumMargin = 0.25f;  // "potentially" visible: a quarter image beyond the border
// Carried primaries: a primary record whose value at x_R is within this fraction of rho of R_start's
// is R_start carried (MemoEval above). [choice] docs/method.md: 1 (the temporal model's own
// tolerance); on the smoke corridor's walk 0.5 carried too few nodes to pay for the value-only
// evaluations, 2 raised the error.
constexpr double kCarryFraction = 1.0;
constexpr uint64_t kSurfaceStream = 0x5354415249430000ull, kVolumeStream = 0x5354564f4c000000ull;
}  // namespace

SpatioTemporalAric::SpatioTemporalAric(const Scene& scene, const RayTracer& tracer, const CacheParams& params,
                                       const RenderSettings& rs, LifetimeParams lifetime)
    : scene_(scene), tracer_(tracer), params_(params), rs_(rs), lp_(lifetime) {
  validateCacheParams(params);
  as_ = aricSettingsFor(scene, params, rs.seed);
  vp_ = volumeParamsFor(params, rs);
  has_media_ = !scene.media.empty();
  axis_ = sceneAxis(scene);
  carry_ = lp_.rho * kCarryFraction;
}

TimeAxis SpatioTemporalAric::sceneAxis(const Scene& scene) {
  std::vector<double> t;
  for (const auto& m : scene.media)
    for (const auto& k : m->keyframes()) t.push_back(k.time);
  return TimeAxis(t);
}

size_t SpatioTemporalAric::memoryBytes() const {
  return surf_.capacity() * sizeof(TemporalRecord<AricRecord>) + vol_.capacity() * sizeof(TemporalRecord<VolumeRecord>) +
         path_.capacity() * sizeof(StudyInstant) + surf_meta_.capacity() * sizeof(SurfaceMeta) +
         vol_key_.capacity() * sizeof(uint64_t);
}

template <class SeenFn>
bool SpatioTemporalAric::seenAtEnd(double t, SeenFn&& seen) const {
  if (path_.empty()) return true;  // no observer path known (e.g. a keyframe added to the daemon): keep the lifetime
  const int k = axis_.segmentOf(t);
  const double lo = k > 0 ? axis_[k - 1] : -std::numeric_limits<double>::infinity();
  bool any = false;
  for (const auto& in : path_)
    if (in.time > lo && in.time <= t) {
      any = true;
      if (seen(in.camera)) return true;
    }
  if (any) return false;
  const StudyInstant* best = nullptr;  // no instant in the step: the one nearest t
  for (const auto& in : path_)
    if (!best || std::fabs(in.time - t) < std::fabs(best->time - t)) best = &in;
  return seen(best->camera);
}

bool SpatioTemporalAric::surfaceVisible(const AricRecord& r, double t) const {
  return seenAtEnd(t, [&](const Camera& c) {
    if (!inFrustum(c, r.p, kFrustumMargin)) return false;
    if (dot(r.n, c.position - r.p) <= 0) return false;  // seen from behind
    return tracer_.visible(c.position, spawnOriginTowards(r.p, r.n, c.position));
  });
}

bool SpatioTemporalAric::volumeVisible(const VolumeRecord& r, double t) const {
  return seenAtEnd(t, [&](const Camera& c) { return inFrustum(c, r.p, kFrustumMargin) && tracer_.visible(c.position, r.p); });
}

AricRecord SpatioTemporalAric::evalSurface(const Vec3& p, const Vec3& n, float floor, uint64_t key, double t,
                                           uint64_t* rays, bool value_only) const {
  AricSettings as = as_;
  as.time = float(t);
  const AricCache maker(scene_, as);
  const PathTracer pt(scene_, tracer_, float(t));
  AricRecord R;
  AricCreateStats st;
  // A non-finite record is returned as it is: the caller rejects it (and counts it).
  maker.createRecord(scene_, pt, p, n, key, floor, &R, &st, value_only);
  *rays += st.rays;
  return R;
}

VolumeRecord SpatioTemporalAric::evalVolume(const Vec3& x, uint64_t key, double t, uint64_t* rays,
                                            bool value_only) const {
  VolumeCacheParams vp = vp_;
  vp.time = float(t);
  const VolumeCache maker(scene_, tracer_, vp);
  VolumeRecord R;
  R.p = x;
  if (!maker.computeRecord(x, key, &R, rays, value_only)) R.phi = Spectrum(std::nanf(""));
  return R;
}

std::unique_ptr<AricCache> SpatioTemporalAric::surfaceAt(double t, bool fully_valid_only) const {
  AricSettings as = as_;
  as.time = float(t);
  auto c = std::make_unique<AricCache>(scene_, as);
  for (const auto& r : surf_) {
    const double f = r.fade(axis_, t);
    if (!(f > 0) || (fully_valid_only && f < 1.0)) continue;
    AricRecord R = r.at(t, lp_.extrapolate_fades);
    R.fade = float(f);
    c->insert(std::move(R));
  }
  return c;
}

std::unique_ptr<VolumeCache> SpatioTemporalAric::volumeAt(double t, bool fully_valid_only) const {
  VolumeCacheParams vp = vp_;
  vp.time = float(t);
  auto c = std::make_unique<VolumeCache>(scene_, tracer_, vp);
  for (const auto& r : vol_) {
    const double f = r.fade(axis_, t);
    if (!(f > 0) || (fully_valid_only && f < 1.0)) continue;
    VolumeRecord R = r.at(t, lp_.extrapolate_fades);
    R.fade = float(f);
    c->insert(R);
  }
  return c;
}

bool SpatioTemporalAric::sync(const Scene& scene, tbb::task_arena& arena, nlohmann::json* stats) {
  const TimeAxis now = sceneAxis(scene);
  const auto& old = axis_.times();
  const auto& cur = now.times();
  if (cur.size() < old.size() || !std::equal(old.begin(), old.end(), cur.begin())) return false;
  uint64_t extended = 0, closed = 0, evaluations = 0, value_evaluations = 0, rejected = 0, carried = 0;
  for (size_t k = old.size(); k < cur.size(); ++k) {
    axis_.append(cur[k]);
    // Each open record is extended independently (its evaluations depend on its id and position
    // only): parallel, deterministic.
    auto extendAll = [&](auto& records, auto eval, auto visible, auto error) {
      std::vector<int> gained(records.size(), 0);
      std::vector<uint64_t> evals(records.size(), 0), vevals(records.size(), 0), carried_n(records.size(), 0);
      std::vector<uint8_t> was_open(records.size(), 0), bad(records.size(), 0);
      arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, records.size()), [&](const tbb::blocked_range<size_t>& rg) {
          for (size_t i = rg.begin(); i != rg.end(); ++i) {
            auto& r = records[i];
            if (!r.open) continue;
            was_open[i] = 1;
            TemporalRecordCost cost;
            auto trial = r;
            auto memo = memoEval<std::decay_t<decltype(r.r_s)>>([&](double t, bool v) { return eval(i, t, v); }, &evals[i],
                                                                &vevals[i], carry_, &carried_n[i]);
            memo.reference(r.t_s, r.r_s);
            gained[i] = extendTemporalRecord(
                axis_, trial, lp_, std::move(memo),
                [&](const auto& rs, double t) { return visible(rs, t); },
                [&](const auto& a, const auto& b) { return error(a, b); }, &cost);
            if (gained[i] > 0 && !(trial.r_m.isFinite() && trial.r_e.isFinite())) {
              r.open = false;  // kept as it was, now closed: it fades out over the new step
              bad[i] = 1;
              continue;
            }
            r = trial;
          }
        });
      });
      for (size_t i = 0; i < records.size(); ++i) {
        evaluations += evals[i];
        value_evaluations += vevals[i];
        carried += carried_n[i];
        if (bad[i]) ++rejected, ++closed;
        else if (gained[i] > 0) ++extended;
        else if (was_open[i] && !records[i].open) ++closed;
      }
    };
    extendAll(
        surf_,
        [&](size_t i, double t, bool value_only) {
          uint64_t rays = 0;
          const AricRecord& R = surf_[i].r_s;
          return evalSurface(R.p, R.n, surf_meta_[i].floor, surf_meta_[i].key, t, &rays, value_only);
        },
        [&](const AricRecord& r, double t) { return surfaceVisible(r, t); },
        [&](const AricRecord& a, const AricRecord& b) { return temporalIrradianceError(a, b); });
    extendAll(
        vol_,
        [&](size_t i, double t, bool value_only) {
          uint64_t rays = 0;
          return evalVolume(vol_[i].r_s.p, vol_key_[i], t, &rays, value_only);
        },
        [&](const VolumeRecord& r, double t) { return volumeVisible(r, t); },
        [&](const VolumeRecord& a, const VolumeRecord& b) { return temporalFluenceError(a, b); });
  }
  if (stats) {
    (*stats)["records_extended"] = stats->value("records_extended", 0) + extended;
    (*stats)["records_closed"] = stats->value("records_closed", 0) + closed;
    (*stats)["extension_evaluations"] = stats->value("extension_evaluations", 0) + evaluations;
    (*stats)["extension_value_evaluations"] = stats->value("extension_value_evaluations", 0) + value_evaluations;
    (*stats)["extension_carried_primaries"] = stats->value("extension_carried_primaries", 0) + carried;
    (*stats)["nonfinite_rejected"] = stats->value("nonfinite_rejected", 0) + rejected;
  }
  return true;
}

nlohmann::json SpatioTemporalAric::build(const StudyInstant& in, tbb::task_arena& arena) {
  const auto t0 = std::chrono::steady_clock::now();
  const double t = in.time;
  const int n_s = axis_.segmentOf(t);
  uint64_t rays = 0, evaluations = 0, value_evaluations = 0, carried = 0, rejected = 0, short_vis = 0, short_photo = 0;
  uint64_t reused_s = 0, reused_v = 0, total_s = 0, total_v = 0, fill_nonfinite = 0, discarded_v = 0;
  // The fills place records with the zones of the values THEY computed; the records created there
  // have their own (R_s, other streams), a little different, so a second fill over them can find a
  // few holes (~15 % more records at an instant). Passes repeat until the view is covered by the
  // temporal records themselves, so building an instant again creates nothing.
  // A batch of new temporal records, in order: their counters summed, the non-finite ones dropped,
  // each other one handed to `keep(j, record)`; returns how many were kept.
  auto collect = [&](auto& made, const std::vector<TemporalRecordCost>& cost, const std::vector<uint64_t>& batch_rays,
                     const std::vector<uint64_t>& batch_evals, const std::vector<uint64_t>& batch_vevals,
                     const std::vector<uint64_t>& batch_carried, auto&& keep) {
    uint64_t kept = 0;
    for (size_t j = 0; j < made.size(); ++j) {
      rays += batch_rays[j];
      evaluations += batch_evals[j];
      value_evaluations += batch_vevals[j];
      carried += batch_carried[j];
      short_vis += cost[j].shortened_visibility;
      short_photo += cost[j].shortened_photometry;
      auto& r = made[j];
      if (!(r.r_s.isFinite() && r.r_m.isFinite() && r.r_e.isFinite())) {
        ++rejected;
        continue;
      }
      keep(j, std::move(r));
      ++kept;
    }
    return kept;
  };
  int pass = 0;
  for (; pass < kMaxBuildPasses; ++pass) {
    // Surface: where does the view need a record that no fully valid one provides?
    std::unique_ptr<AricCache> fill = surfaceAt(t, true);
    const size_t held_s = fill->records().size();
    if (pass == 0) reused_s = held_s;
    RenderSettings rs = rs_;
    rs.time = float(t);
    AricCreateStats cs;
    fill->fillFromCamera(scene_, tracer_, in.camera, arena, &cs);
    fill->fillFromRenderSamples(scene_, tracer_, in.camera, rs, arena, &cs);
    rays += cs.rays;
    fill_nonfinite += cs.nonfinite;
    const auto& placed = fill->records();
    const size_t new_s = placed.size() - held_s;
    std::vector<TemporalRecord<AricRecord>> made_s(new_s);
    std::vector<TemporalRecordCost> cost_s(new_s);
    std::vector<uint64_t> rays_s(new_s, 0), evals_s(new_s, 0), vevals_s(new_s, 0), carried_s(new_s, 0);
    const uint64_t first_s = next_key_;
    next_key_ += new_s;
    std::vector<float> floor_s(new_s, 0);
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<size_t>(0, new_s), [&](const tbb::blocked_range<size_t>& rg) {
        for (size_t j = rg.begin(); j != rg.end(); ++j) {
          const AricRecord& P = placed[held_s + j];
          const float dist = length(P.p - in.camera.position);
          const float floor =
              std::min(std::max(as_.rmin, as_.pixel_floor * pixelFootprint(in.camera, dist)), as_.rmax);
          floor_s[j] = floor;
          const uint64_t key = hashCombine(kSurfaceStream, first_s + j);
          made_s[j] = createTemporalRecord<AricRecord>(
              axis_, n_s, t, lp_,
              memoEval<AricRecord>(
                  [&](double tt, bool v) { return evalSurface(P.p, P.n, floor, key, tt, &rays_s[j], v); },
                  &evals_s[j], &vevals_s[j], carry_, &carried_s[j]),
              [&](const AricRecord& r, double tt) { return surfaceVisible(r, tt); },
              [&](const AricRecord& a, const AricRecord& b) { return temporalIrradianceError(a, b); }, &cost_s[j]);
        }
      });
    });
    const uint64_t created_s = collect(made_s, cost_s, rays_s, evals_s, vevals_s, carried_s, [&](size_t j, TemporalRecord<AricRecord>&& r) {
      // Extensions re-evaluate the record with the same streams and floor.
      r.id = uint32_t(surf_.size());
      surf_meta_.push_back({hashCombine(kSurfaceStream, first_s + j), floor_s[j]});
      surf_.push_back(std::move(r));
    });
    fill.reset();

    // Volume: the chi test along the instant's camera rays, over the fully valid volume records.
    uint64_t created_v = 0;
    if (has_media_) {
      std::unique_ptr<VolumeCache> vfill = volumeAt(t, true);
      const uint64_t held_v = vfill->records().size();
      if (pass == 0) reused_v = held_v;
      // The fill evaluates the records it places as their R_start (at T_s, with the record's own
      // streams), which the temporal record then keeps: one evaluation per record saved (the fill's
      // record was computed at t and then discarded). Coverage within the fill is decided with the
      // zones at T_s; the next pass checks the view against the records at t.
      const int n_axis = axis_.size();
      const double t_start = n_axis == 0 ? t : axis_[std::clamp(n_s, 0, n_axis - 1)];
      uint64_t tbits = 0;
      std::memcpy(&tbits, &t, sizeof(tbits));
      const uint64_t salt = hashCombine(hashCombine(kVolumeStream, tbits), uint64_t(pass));
      vfill->setRecordMaker([&](const Vec3& x, uint64_t key, VolumeRecord* out, uint64_t* r) {
        *out = evalVolume(x, hashCombine(salt, key), t_start, r);
        return out->isFinite();
      });
      VolumeCacheStats vst;
      vfill->fill(in.camera, arena, &vst);
      rays += vst.rays;
      const auto& vplaced = vfill->records();
      const size_t new_v = vplaced.size() - held_v;
      discarded_v += vst.computed - new_v - vst.rejected_nonfinite;  // evaluated, then covered in the round
      std::vector<TemporalRecord<VolumeRecord>> made_v(new_v);
      std::vector<TemporalRecordCost> cost_v(new_v);
      std::vector<uint64_t> rays_v(new_v, 0), evals_v(new_v, 0), vevals_v(new_v, 0), carried_v(new_v, 0);
      std::vector<uint64_t> keys_v(new_v, 0);
      next_key_ += new_v;  // (volume keys come from the fill now; kept so surface keys do not move)
      arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, new_v), [&](const tbb::blocked_range<size_t>& rg) {
          for (size_t j = rg.begin(); j != rg.end(); ++j) {
            VolumeRecord r_start = vplaced[held_v + j];
            r_start.id = 0;
            const Vec3 x = r_start.p;
            const uint64_t key = hashCombine(salt, vfill->recordKey(held_v + j));
            keys_v[j] = key;
            auto eval = memoEval<VolumeRecord>(
                [&](double tt, bool v) { return evalVolume(x, key, tt, &rays_v[j], v); }, &evals_v[j], &vevals_v[j],
                carry_, &carried_v[j]);
            eval.seed(t_start, std::move(r_start));
            made_v[j] = createTemporalRecord<VolumeRecord>(
                axis_, n_s, t, lp_, std::move(eval),
                [&](const VolumeRecord& r, double tt) { return volumeVisible(r, tt); },
                [&](const VolumeRecord& a, const VolumeRecord& b) { return temporalFluenceError(a, b); }, &cost_v[j]);
          }
        });
      });
      created_v = collect(made_v, cost_v, rays_v, evals_v, vevals_v, carried_v, [&](size_t j, TemporalRecord<VolumeRecord>&& r) {
        r.id = uint32_t(vol_.size());
        vol_key_.push_back(keys_v[j]);
        vol_.push_back(std::move(r));
      });
    }
    total_s += created_s;
    total_v += created_v;
    if (created_s + created_v == 0) break;
  }
  return {{"time", t},
          {"records_created", total_s + total_v},
          {"records_reused", reused_s + reused_v},
          {"surface_records_created", total_s},
          {"volume_records_created", total_v},
          {"surface_records_held", reused_s},
          {"volume_records_held", reused_v},
          {"evaluations", evaluations},
          {"value_evaluations", value_evaluations},
          {"carried_primaries", carried},
          {"volume_records_discarded", discarded_v},
          {"lifetime_steps_cut_visibility", short_vis},
          {"lifetime_steps_cut_photometry", short_photo},
          {"build_rays", rays},
          {"build_passes", pass + (pass < kMaxBuildPasses ? 1 : 0)},
          {"nonfinite_rejected", rejected + fill_nonfinite},
          {"build_seconds", since(t0)}};
}

MethodResult SpatioTemporalAric::render(const StudyInstant& in, tbb::task_arena& arena,
                                        const ProgressCallback& progress) const {
  const auto t0 = std::chrono::steady_clock::now();
  const double t = in.time;
  const std::unique_ptr<AricCache> surf = surfaceAt(t, false);
  const std::unique_ptr<VolumeCache> vol = volumeAt(t, false);
  if (progress && !progress(0.05)) return {};
  RenderSettings rs = rs_;
  rs.time = float(t);
  VolumeCacheStats vst;
  uint64_t surface_misses = 0;
  MethodResult r;
  r.image = renderFromRecords(scene_, *surf, *vol, in.camera, rs, arena, &vst, &surface_misses);
  if (!params_.records_png.empty()) surf->writeRecordsPng(r.image, in.camera, tracer_, params_.records_png);
  if (progress) progress(1.0);
  r.stats = {{"method", "aric"},
             {"cache", "spatio-temporal"},
             {"wall_seconds", since(t0)},
             {"render_seconds", vst.render_seconds},
             {"rays", vst.rays},
             {"records", surf->records().size()},
             {"volume_records", vol->records().size()},
             {"volume_zone", volumeZoneName(vp_.zone)},
             {"records_alive", surf->records().size() + vol->records().size()},
             {"records_total", surf_.size() + vol_.size()},
             {"cache_memory_bytes", memoryBytes()},
             {"render_misses", surface_misses},
             {"volume_render_misses", vst.render_misses},
             {"volume_render_relaxed", vst.render_relaxed},
             {"volume_render_points", vst.render_points},
             {"render_edge_pixels", vst.render_edge_pixels},
             {"render_edge_samples", vst.render_edge_samples},
             {"nonfinite_rejected", vst.rejected_nonfinite}};
  return r;
}

}  // namespace smokevis
