#pragma once
// Spatio-temporal records (METHOD.md section 4; Ribardiere's thesis, "Cache d'eclairement
// spatio-temporel"; Gautron et al. 2007 for the temporal-gradient idea, literature.md 1.5).
//
// Time is cut into KEYFRAMES T_0 < ... < T_{N-1} (smoke known) and intermediate instants (smoke
// linearly blended, core/media.h). A record created for an instant t in [T_n, T_{n+1}) lives on the
// keyframe indices [n_s, n_e] = [n, n + K] (K <= K_max, the lifetime Delta_T_max counted in keyframe
// steps, [choice] docs/method.md) and holds three PRIMARY records, full payloads evaluated at
//   T_s = T_{n_s},  T_m = (T_s + T_e) / 2,  T_e = T_{n_e}.
// Every stored quantity q (irradiance / fluence, gradients, axis lengths = the zone shape) follows
// the second-order (Lagrange) model through them,
//   q(t) = q_s l_s(t) + q_m l_m(t) + q_e l_e(t),
//   l_s = (t-T_m)(t-T_e)/((T_s-T_m)(T_s-T_e)),  l_m = (t-T_s)(t-T_e)/((T_m-T_s)(T_m-T_e)),
//   l_e = (t-T_s)(t-T_m)/((T_e-T_s)(T_e-T_m)),
// and is held constant outside [T_s, T_e] (the slides' "zones constantes").
//
// Fade weight (METHOD 4.3, no popping): w_f = (t - T_{s-1})/(T_s - T_{s-1}) on [T_{s-1}, T_s],
// 1 on [T_s, T_e], 1 - (t - T_e)/(T_{e+1} - T_e) on [T_e, T_{e+1}], 0 elsewhere. Where the
// neighbouring keyframe does not exist (n_s = 0, or n_e = N-1) the smoke is constant beyond the
// axis (core/media.h clamps), so the record stays fully valid there: w_f = 1 for t < T_0 when
// n_s = 0, and for t > T_{N-1} when n_e = N-1 (an OPEN end, which a new keyframe may extend).
//
// Lifetime adaptation (METHOD 4.4): a lifetime [n_s, n_e] is ACCEPTED when
//  * visibility: the record is (potentially) visible to the observer at T_e (not tested for the
//    first step n_e = n_s + 1: the record is needed in [T_n, T_{n+1})), and
//  * photometry: with R_s, R_m, R_e evaluated, the model matches direct evaluations at `checks`
//    instants strictly between the nodes (default 2: the quarter points) within rho (the caller's
//    relative error, photometric).
// Two searches for the longest accepted lifetime up to K_max (LifetimeParams::grow):
//  * shorten (the slides' wording): from n_e = n_s + K_max, n_e -= 1 while visibility, then
//    photometry, fails. A record accepted at K_max costs 5 evaluations (R_s, R_m, R_e, two checks:
//    all on keyframes), one cut to a single step 10.
//  * grow: from n_e = n_s + 1, n_e += 1 while the longer lifetime is accepted (a failed step keeps
//    the previous one). A single-step record costs 5 evaluations, one grown to K_max = 4 steps 10
//    (the evaluations of shorter lifetimes are nodes and checks of longer ones; the caller's eval
//    may memoise them). A check compares only what `error` reads, so the evaluator may give it a
//    cheaper value-only evaluation (checkValue below; the spatio-temporal ARIC's skips the zone and
//    gradient fits, ~90 % of a volume record's cost). [choice] docs/method.md: which one a study uses.
// Both give the same lifetime when acceptance is monotone in n_e (a lifetime accepted implies every
// shorter one is).
// A static time axis (N <= 1), or a record created at or after the last keyframe, gets ONE
// primary record (R_m = R_e = R_s) and no adaptation: the plain cache at no extra cost.
//
// The payload P is any record type (surface ARIC, volume ARIC, tests' toys) for which
// TemporalTraits<P>::combine(a, ca, b, cb, c, cc) forms ca a + cb b + cc c of every stored quantity
// and keeps the result valid (non-negative values, lengths > 0, position of a).
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace smokevis {

// The keyframe times, strictly increasing.
class TimeAxis {
 public:
  TimeAxis() = default;
  // Sorts and removes duplicates; throws InputError("", "keyframes", ...) on a non-finite time.
  explicit TimeAxis(std::vector<double> keyframes);
  // Appends T (> every known keyframe; InputError otherwise); returns its index.
  int append(double T);
  int size() const { return int(T_.size()); }
  double operator[](int n) const { return T_[size_t(n)]; }
  bool isStatic() const { return T_.size() <= 1; }
  // n with T_n <= t < T_{n+1}, clamped to [0, N-1] (0 for an empty axis).
  int segmentOf(double t) const;
  const std::vector<double>& times() const { return T_; }

 private:
  std::vector<double> T_;
};

// Lagrange weights of the quadratic through (t0, t1, t2) at t; t0 == t2 gives (1, 0, 0).
void quadraticWeights(double t0, double t1, double t2, double t, double w[3]);

// Fade weight w_f of a record living on keyframe indices [n_s, n_e] of `axis` at time t (above).
double fadeWeight(const TimeAxis& axis, int n_s, int n_e, double t);

template <class P>
struct TemporalTraits;  // specialise: static P combine(const P&, double, const P&, double, const P&, double)

struct LifetimeParams {
  int max_steps = 4;   // Delta_T_max in keyframe steps (K_max >= 1)
  double rho = 0.05;   // relative tolerance of the temporal model (photometric)
  int checks = 2;      // direct evaluations between the nodes per photometric test
  bool adapt_visibility = true;
  bool adapt_photometry = true;
  // In the fade zones [T_{s-1}, T_s] and [T_e, T_{e+1}]: continue the quadratic model (true, for
  // records whose model passed the photometric test) or hold R_start / R_end (the slides'
  // "zones constantes"). [choice] docs/method.md: holding biases every hand-over by the lighting
  // change over one keyframe step.
  bool extrapolate_fades = true;
  bool grow = false;   // search the lifetime upwards from one step (above) instead of down from K_max
};

struct TemporalRecordCost {
  uint64_t evaluations = 0;          // primary-record evaluations (the expensive part)
  uint64_t shortened_visibility = 0; // keyframe steps removed by the visibility test
  uint64_t shortened_photometry = 0; // ... by the photometric test
};

template <class P>
struct TemporalRecord {
  int n_s = 0, n_e = 0;      // keyframe indices of T_start, T_end
  double t_s = 0, t_m = 0, t_e = 0;
  P r_s, r_m, r_e;           // R_start, R_mid, R_end
  bool open = false;         // end clipped by the last known keyframe: a new keyframe may extend it
  bool model_ok = true;      // the temporal model passed the photometric test (false: kept at one step)
  uint32_t id = 0;

  bool isConstant() const { return !(t_e > t_s); }
  // Whether at(t) holds a primary record unchanged (no combination needed).
  bool holds(double t, bool extrapolate_fades) const {
    return isConstant() || ((t <= t_s || t >= t_e) && !(extrapolate_fades && model_ok));
  }
  // The payload at t: quadratic in [t_s, t_e]; outside, the quadratic continued (extrapolate_fades
  // and model_ok) or held constant (r_s / r_e).
  P at(double t, bool extrapolate_fades = false) const {
    if (isConstant()) return r_s;
    if (!(extrapolate_fades && model_ok)) {
      if (t <= t_s) return r_s;
      if (t >= t_e) return r_e;
    }
    if (t == t_s) return r_s;
    if (t == t_e) return r_e;
    double w[3];
    quadraticWeights(t_s, t_m, t_e, t, w);
    return TemporalTraits<P>::combine(r_s, w[0], r_m, w[1], r_e, w[2]);
  }
  double fade(const TimeAxis& axis, double t) const { return fadeWeight(axis, n_s, n_e, t); }
};

namespace temporal_detail {
enum class ModelTest { passed, failed, untested };
// K_max (at least one step), and the last keyframe a record starting at n_s may reach: min(n_s + K_max, N - 1).
inline int maxSteps(const LifetimeParams& lp) { return lp.max_steps < 1 ? 1 : lp.max_steps; }
inline int lifetimeCap(const TimeAxis& axis, int n_s, const LifetimeParams& lp) {
  const int last = axis.size() - 1, c = n_s + maxSteps(lp);
  return c < last ? c : last;
}
// The direct evaluation a photometric check compares with: eval.value(t) where the evaluator has
// one (a cheaper evaluation exact in what `error` reads, e.g. the irradiance without the zone and
// gradients), else the full eval(t).
template <class EvalFn>
auto checkValue(EvalFn& eval, double t) {
  if constexpr (requires { eval.value(t); })
    return eval.value(t);
  else
    return eval(t);
}
// R_m, R_e for the current n_e, and the photometric test.
template <class P, class EvalFn, class ErrorFn>
ModelTest fillAndTest(const TimeAxis& axis, TemporalRecord<P>& r, const LifetimeParams& lp, EvalFn& eval,
                 ErrorFn& error, TemporalRecordCost* cost) {
  r.t_e = axis[r.n_e];
  r.t_m = 0.5 * (r.t_s + r.t_e);
  r.r_m = eval(r.t_m);
  r.r_e = eval(r.t_e);
  if (cost) cost->evaluations += 2;
  if (!lp.adapt_photometry) return ModelTest::passed;
  // One step is the shortest lifetime, kept whatever the test says; the test then only decides
  // whether the model may be continued into the fade zones. Without that, it is not run (untested:
  // model_ok false, never continued; two evaluations saved per single-step record).
  if (r.n_e == r.n_s + 1 && !lp.extrapolate_fades) return ModelTest::untested;
  const int m = lp.checks < 1 ? 1 : lp.checks;
  for (int j = 0; j < m; ++j) {
    const double t = r.t_s + (r.t_e - r.t_s) * (2.0 * j + 1.0) / (2.0 * m);
    if (t == r.t_m) continue;  // a node: exact by construction
    const P direct = checkValue(eval, t);
    if (cost) ++cost->evaluations;
    if (!(error(r.at(t), direct) <= lp.rho)) return ModelTest::failed;
  }
  return ModelTest::passed;
}
}  // namespace temporal_detail

namespace temporal_detail {
// The steps (n_e, cap] a lifetime search did not grant, attributed as the shortening search
// attributes them: those at the end the record is not visible at go to visibility (counted from
// cap down to the first visible one), the rest to photometry.
template <class P, class VisibleFn>
void countNotGranted(const TimeAxis& axis, const TemporalRecord<P>& r, int cap, const LifetimeParams& lp,
                     VisibleFn& visible, TemporalRecordCost* cost) {
  if (!cost || cap <= r.n_e) return;
  int invisible = 0;
  if (lp.adapt_visibility)
    for (int k = cap; k > r.n_e && !visible(r.r_s, axis[k]); --k) ++invisible;
  cost->shortened_visibility += uint64_t(invisible);
  cost->shortened_photometry += uint64_t(cap - r.n_e - invisible);
}

// Lengthens r one keyframe step at a time while the longer lifetime is accepted, up to K_max and
// the last keyframe; a failed step keeps r and closes it (the steps not granted are counted by
// countNotGranted). Returns the steps gained.
template <class P, class EvalFn, class VisibleFn, class ErrorFn>
int grow(const TimeAxis& axis, TemporalRecord<P>& r, const LifetimeParams& lp, EvalFn& eval, VisibleFn& visible,
         ErrorFn& error, TemporalRecordCost* cost) {
  const int N = axis.size();
  const int kmax = maxSteps(lp);
  const int cap = lifetimeCap(axis, r.n_s, lp);
  int gained = 0;
  while (r.n_e < cap) {
    TemporalRecord<P> trial = r;
    ++trial.n_e;
    if ((lp.adapt_visibility && !visible(r.r_s, axis[trial.n_e])) ||
        fillAndTest(axis, trial, lp, eval, error, cost) == ModelTest::failed) {
      countNotGranted(axis, r, cap, lp, visible, cost);
      r.open = false;
      break;
    }
    trial.model_ok = trial.n_e > trial.n_s + 1 || lp.extrapolate_fades;  // false: a single step, untested
    r = trial;
    ++gained;
  }
  r.open = r.open && r.n_e >= N - 1 && r.n_e - r.n_s < kmax;
  return gained;
}
}  // namespace temporal_detail

// Creates the record needed at an instant of segment n_s = axis.segmentOf(t) (t_static: the time
// used when the axis is empty). eval(t) -> P evaluates a primary record at the record's position
// (and eval.value(t), if eval has it, what the photometric checks compare: checkValue above);
// visible(const P& r_start, double t) -> bool says whether it is (potentially) visible to the
// observer at t; error(const P& predicted, const P& direct) -> double is the relative error.
template <class P, class EvalFn, class VisibleFn, class ErrorFn>
TemporalRecord<P> createTemporalRecord(const TimeAxis& axis, int n_s, double t_static, const LifetimeParams& lp,
                                       EvalFn&& eval, VisibleFn&& visible, ErrorFn&& error,
                                       TemporalRecordCost* cost = nullptr) {
  TemporalRecord<P> r;
  const int N = axis.size();
  r.n_s = N == 0 ? 0 : (n_s < 0 ? 0 : (n_s > N - 1 ? N - 1 : n_s));
  r.t_s = N == 0 ? t_static : axis[r.n_s];
  r.r_s = eval(r.t_s);
  if (cost) ++cost->evaluations;
  const int kmax = temporal_detail::maxSteps(lp);
  if (N <= 1 || r.n_s >= N - 1) {  // static: one primary record, valid onwards
    r.n_e = r.n_s;
    r.t_m = r.t_e = r.t_s;
    r.r_m = r.r_e = r.r_s;
    r.open = true;
    return r;
  }
  if (lp.grow) {
    r.n_e = r.n_s + 1;
    r.open = true;
    const auto test = temporal_detail::fillAndTest(axis, r, lp, eval, error, cost);
    r.model_ok = test == temporal_detail::ModelTest::passed;
    if (test != temporal_detail::ModelTest::failed) {
      temporal_detail::grow(axis, r, lp, eval, visible, error, cost);
    } else {
      temporal_detail::countNotGranted(axis, r, temporal_detail::lifetimeCap(axis, r.n_s, lp), lp, visible, cost);
      r.open = false;
    }
    return r;
  }
  r.n_e = temporal_detail::lifetimeCap(axis, r.n_s, lp);
  r.open = r.n_s + kmax > N - 1;  // clipped by the last known keyframe
  if (lp.adapt_visibility)
    while (r.n_e > r.n_s + 1 && !visible(r.r_s, axis[r.n_e])) {
      --r.n_e;
      r.open = false;
      if (cost) ++cost->shortened_visibility;
    }
  for (;;) {
    r.model_ok = temporal_detail::fillAndTest(axis, r, lp, eval, error, cost) == temporal_detail::ModelTest::passed;
    if (r.model_ok || r.n_e <= r.n_s + 1) break;
    --r.n_e;
    r.open = false;
    if (cost) ++cost->shortened_photometry;
  }
  return r;
}

// After keyframes were appended to `axis`: tries to extend an open record one keyframe step at a
// time (up to K_max and the new last keyframe), with the same visibility and photometric tests.
// A step that fails closes the record (it then fades out over the new step). Returns the number of
// steps gained. Constant records (created at the old last keyframe) become quadratic ones.
template <class P, class EvalFn, class VisibleFn, class ErrorFn>
int extendTemporalRecord(const TimeAxis& axis, TemporalRecord<P>& r, const LifetimeParams& lp, EvalFn&& eval,
                         VisibleFn&& visible, ErrorFn&& error, TemporalRecordCost* cost = nullptr) {
  if (!r.open) return 0;
  return temporal_detail::grow(axis, r, lp, eval, visible, error, cost);
}

}  // namespace smokevis
