// Spatio-temporal records: time axis, Lagrange weights, the fade weight w_f (continuity, no jumps),
// the quadratic temporal model against direct evaluations (smoke whose extinction varies
// quadratically in time), and the two lifetime adaptations.
#include "cache/temporal_record.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "cache/temporal_volume_record.h"
#include "core/error.h"

namespace smokevis {

// A scalar payload for the generic tests.
struct ScalarPayload {
  double v = 0;
};
template <>
struct TemporalTraits<ScalarPayload> {
  static ScalarPayload combine(const ScalarPayload& a, double ca, const ScalarPayload& b, double cb,
                               const ScalarPayload& c, double cc) {
    return {ca * a.v + cb * b.v + cc * c.v};
  }
};

namespace {

double relErr(const ScalarPayload& p, const ScalarPayload& d) { return std::fabs(p.v - d.v) / std::fabs(d.v); }
auto always = [](const ScalarPayload&, double) { return true; };

TEST(TimeAxis, SegmentsAndAppend) {
  TimeAxis ax({3.0, 0.0, 1.0, 1.0});
  ASSERT_EQ(ax.size(), 3);
  EXPECT_EQ(ax.segmentOf(-5), 0);
  EXPECT_EQ(ax.segmentOf(0.0), 0);
  EXPECT_EQ(ax.segmentOf(0.99), 0);
  EXPECT_EQ(ax.segmentOf(1.0), 1);
  EXPECT_EQ(ax.segmentOf(2.5), 1);
  EXPECT_EQ(ax.segmentOf(3.0), 2);
  EXPECT_EQ(ax.segmentOf(99.0), 2);
  EXPECT_EQ(ax.append(4.0), 3);
  EXPECT_THROW(ax.append(4.0), InputError);
  EXPECT_THROW(TimeAxis({0.0, std::nan("")}), InputError);
  EXPECT_EQ(TimeAxis().segmentOf(7.0), 0);
}

TEST(TemporalRecord, QuadraticWeightsReproduceQuadratics) {
  auto q = [](double t) { return 2.0 - 3.0 * t + 0.7 * t * t; };
  const double t0 = 1.0, t1 = 2.5, t2 = 4.0;
  for (double t = 0.0; t <= 5.0; t += 0.125) {
    double w[3];
    quadraticWeights(t0, t1, t2, t, w);
    EXPECT_NEAR(w[0] + w[1] + w[2], 1.0, 1e-12);
    EXPECT_NEAR(w[0] * q(t0) + w[1] * q(t1) + w[2] * q(t2), q(t), 1e-10);
  }
  double w[3];
  quadraticWeights(2.0, 2.0, 2.0, 3.0, w);
  EXPECT_EQ(w[0], 1.0);
}

TEST(TemporalRecord, FadeWeightIsContinuousAndMatchesTheSlides) {
  const TimeAxis ax({0.0, 1.0, 2.0, 4.0, 5.0, 6.0});
  // Record on [T_2, T_4] = [2, 5]: fades in over [1, 2], out over [5, 6].
  EXPECT_EQ(fadeWeight(ax, 2, 4, 0.5), 0.0);
  EXPECT_EQ(fadeWeight(ax, 2, 4, 1.0), 0.0);
  EXPECT_NEAR(fadeWeight(ax, 2, 4, 1.25), 0.25, 1e-12);
  EXPECT_EQ(fadeWeight(ax, 2, 4, 2.0), 1.0);
  EXPECT_EQ(fadeWeight(ax, 2, 4, 3.3), 1.0);
  EXPECT_EQ(fadeWeight(ax, 2, 4, 5.0), 1.0);
  EXPECT_NEAR(fadeWeight(ax, 2, 4, 5.75), 0.25, 1e-12);
  EXPECT_EQ(fadeWeight(ax, 2, 4, 6.0), 0.0);
  // Continuity: no step larger than the steepest ramp allows (slope 1 / (shortest step)).
  const double dt = 1e-3;
  for (int ns = 0; ns < 5; ++ns)
    for (int ne = ns; ne < 6; ++ne) {
      double prev = fadeWeight(ax, ns, ne, -1.0);
      for (double t = -1.0 + dt; t <= 7.0; t += dt) {
        const double w = fadeWeight(ax, ns, ne, t);
        EXPECT_LE(std::fabs(w - prev), dt * 1.0 + 1e-9) << ns << " " << ne << " t=" << t;
        EXPECT_GE(w, 0.0);
        EXPECT_LE(w, 1.0);
        prev = w;
      }
    }
  // Open ends: the first record is valid before T_0, a record ending at the last keyframe after it.
  EXPECT_EQ(fadeWeight(ax, 0, 2, -3.0), 1.0);
  EXPECT_EQ(fadeWeight(ax, 3, 5, 100.0), 1.0);
}

TEST(TemporalRecord, FadeHandsOverBetweenRecordsWithoutJumps) {
  // Record A lives on [T0, T2], B on [T2, T4]; with constant values a, b the fade-blended value
  // (w_A a + w_B b) / (w_A + w_B) goes from a to b continuously over [T1, T3].
  const TimeAxis ax({0.0, 1.0, 2.0, 3.0, 4.0});
  const double a = 1.0, b = 3.0, dt = 1e-3;
  double prev = a;
  for (double t = 0.0; t <= 4.0; t += dt) {
    const double wa = fadeWeight(ax, 0, 2, t), wb = fadeWeight(ax, 2, 4, t);
    ASSERT_GT(wa + wb, 0.0);
    const double v = (wa * a + wb * b) / (wa + wb);
    EXPECT_LE(std::fabs(v - prev), 2.0 * (b - a) * dt + 1e-9) << t;
    prev = v;
  }
  EXPECT_NEAR(prev, b, 1e-9);
}

// Both lifetime searches (cache/temporal_record.h): shortening from K_max and growing from one step.
class LifetimeSearch : public ::testing::TestWithParam<bool> {
 protected:
  LifetimeParams params() const {
    LifetimeParams lp;
    lp.grow = GetParam();
    return lp;
  }
};
INSTANTIATE_TEST_SUITE_P(TemporalRecord, LifetimeSearch, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& i) { return i.param ? "grow" : "shorten"; });

// Counts the distinct instants evaluated (the caller memoises repeated ones, as the cache does).
template <class F>
struct CountingEval {
  F f;
  std::vector<double>* seen;
  auto operator()(double t) const {
    if (std::find(seen->begin(), seen->end(), t) == seen->end()) seen->push_back(t);
    return f(t);
  }
};

TEST_P(LifetimeSearch, ExactForAQuantityQuadraticInTime) {
  const TimeAxis ax({0, 1, 2, 3, 4, 5, 6});
  auto f = [](double t) { return ScalarPayload{5.0 + 2.0 * t - 0.3 * t * t}; };
  std::vector<double> seen;
  CountingEval<decltype(f)> eval{f, &seen};
  LifetimeParams lp = params();
  lp.max_steps = 4;
  lp.rho = 1e-6;
  TemporalRecordCost cost;
  const auto r = createTemporalRecord<ScalarPayload>(ax, 1, 0.0, lp, eval, always, relErr, &cost);
  EXPECT_EQ(r.n_s, 1);
  EXPECT_EQ(r.n_e, 5);  // never shortened: the model is exact
  EXPECT_FALSE(r.open);
  EXPECT_EQ(cost.shortened_photometry, 0u);
  // Shorten: R_s, R_m, R_e and two checks, all on keyframes. Grow: 5 for the first step, then per
  // step the new R_e and one new check (+ nothing at the 4th: its check points are known) = 10.
  EXPECT_EQ(seen.size(), GetParam() ? 10u : 5u);
  for (double t = 1.0; t <= 5.0; t += 0.05) EXPECT_NEAR(r.at(t).v, f(t).v, 1e-9);
  // Constant outside the lifetime.
  EXPECT_EQ(r.at(0.2).v, f(1.0).v);
  EXPECT_EQ(r.at(5.8).v, f(5.0).v);
}

TEST(TemporalRecord, GrowingIsCheaperForShortLifetimes) {
  // A quantity the quadratic model follows over one keyframe step (error 5.5 % at the quarter
  // points) but not over two or more (16 %, 42 %, 150 %): both searches keep one step, growing
  // evaluates fewer distinct instants (shortening tries 4, 3 and 2 steps first).
  const TimeAxis ax({0, 1, 2, 3, 4, 5, 6});
  auto f = [](double t) { return ScalarPayload{2.0 + std::sin(2.2 * t)}; };
  size_t distinct[2] = {0, 0};
  for (int grow = 0; grow < 2; ++grow) {
    std::vector<double> seen;
    CountingEval<decltype(f)> eval{f, &seen};
    LifetimeParams lp;
    lp.grow = grow == 1;
    lp.max_steps = 4;
    lp.rho = 0.08;
    TemporalRecordCost cost;
    const auto r = createTemporalRecord<ScalarPayload>(ax, 1, 0.0, lp, eval, always, relErr, &cost);
    EXPECT_EQ(r.n_e, 2) << grow;
    EXPECT_TRUE(r.model_ok);
    EXPECT_EQ(cost.shortened_photometry, 3u) << grow;  // the three steps up to K_max not granted
    distinct[grow] = seen.size();
  }
  EXPECT_LT(distinct[1], distinct[0]);
}

TEST_P(LifetimeSearch, ASingleStepNeedsNoChecksWhenFadesHold) {
  // In studies the fade zones hold R_start / R_end (extrapolate_fades false): a record that can
  // only live one step (the next keyframe is the last) is R_s, R_m, R_e, with no photometric check.
  const TimeAxis ax({0, 1, 2, 3});
  auto f = [](double t) { return ScalarPayload{1.0 + t * t * t}; };
  LifetimeParams lp = params();
  lp.extrapolate_fades = false;
  TemporalRecordCost cost;
  const auto r = createTemporalRecord<ScalarPayload>(ax, 2, 0.0, lp, f, always, relErr, &cost);
  EXPECT_EQ(r.n_e, 3);
  EXPECT_EQ(cost.evaluations, 3u);
  EXPECT_FALSE(r.model_ok);  // untested: never continued past its nodes
  EXPECT_EQ(r.at(3.5).v, f(3.0).v);
  // A record that may live longer is still tested at every longer lifetime.
  TemporalRecordCost c2;
  const auto r2 = createTemporalRecord<ScalarPayload>(ax, 0, 0.0, lp, f, always, relErr, &c2);
  EXPECT_GT(c2.evaluations, 3u);
  EXPECT_GE(r2.n_e, 1);
}

// A payload that remembers whether it came from a full evaluation.
struct TaggedPayload {
  double v = 0;
  bool full = true;
};
}  // namespace
template <>
struct TemporalTraits<TaggedPayload> {
  static TaggedPayload combine(const TaggedPayload& a, double ca, const TaggedPayload& b, double cb,
                               const TaggedPayload& c, double cc) {
    return {ca * a.v + cb * b.v + cc * c.v, a.full && b.full && c.full};
  }
};
namespace {
// An evaluator with a value-only evaluation (cache/temporal_record.h checkValue), counting both.
template <class F>
struct ValueEval {
  F f;
  int* n_full;
  int* n_value;
  TaggedPayload operator()(double t) const {
    ++*n_full;
    return {f(t), true};
  }
  TaggedPayload value(double t) const {
    ++*n_value;
    return {f(t), false};
  }
};

TEST_P(LifetimeSearch, ChecksUseTheValueOnlyEvaluationAndNodesTheFullOne) {
  // The same lifetimes and nodes as with full evaluations everywhere; every check is value-only,
  // every node full. f follows the quadratic over two steps only (rho 8 %), so the search runs
  // checks that pass and checks that fail.
  const TimeAxis ax({0, 1, 2, 3, 4, 5, 6});
  auto f = [](double t) { return 2.0 + std::sin(1.1 * t); };
  LifetimeParams lp = params();
  lp.rho = 0.08;
  auto err = [](const TaggedPayload& p, const TaggedPayload& d) { return std::fabs(p.v - d.v) / std::fabs(d.v); };
  auto vis = [](const TaggedPayload&, double) { return true; };
  int full_only = 0;
  auto plain = [&](double t) {
    ++full_only;
    return TaggedPayload{f(t), true};
  };
  const auto ref = createTemporalRecord<TaggedPayload>(ax, 1, 0.0, lp, plain, vis, err);
  int full = 0, value = 0;
  ValueEval<decltype(f)> ev{f, &full, &value};
  const auto r = createTemporalRecord<TaggedPayload>(ax, 1, 0.0, lp, ev, vis, err);
  EXPECT_GT(ref.n_e, ref.n_s + 1);  // lived more than one step: checks were run and passed
  EXPECT_EQ(r.n_e, ref.n_e);
  EXPECT_EQ(r.model_ok, ref.model_ok);
  EXPECT_EQ(r.r_m.v, ref.r_m.v);
  EXPECT_EQ(r.r_e.v, ref.r_e.v);
  EXPECT_TRUE(r.r_s.full && r.r_m.full && r.r_e.full);
  EXPECT_GT(value, 0);
  EXPECT_EQ(full + value, full_only);  // each check moved from a full to a value-only evaluation
}

// Point light of intensity I at distance d in smoke whose extinction at the keyframes varies
// quadratically in time, sigma(T_n) = s0 + s1 T_n + s2 T_n^2, blended linearly between keyframes
// (core/media.h): fluence phi = I exp(-sigma d) / d^2, axis lengths d_k = 1 / (sigma + 0.2)
// (the zone shrinks as the smoke thickens), G1 = dphi/dD along +x.
struct QuadraticSmoke {
  TimeAxis axis;
  double s0 = 0.05, s1 = 0.01, s2 = 0.002, d = 2.0, I = 100.0;
  double sigma(double t) const {
    int n = axis.segmentOf(t);
    if (n >= axis.size() - 1) n = axis.size() - 2;
    const double Ta = axis[n], Tb = axis[n + 1];
    auto sk = [&](double T) { return s0 + s1 * T + s2 * T * T; };
    const double w = std::clamp((t - Ta) / (Tb - Ta), 0.0, 1.0);
    return (1 - w) * sk(Ta) + w * sk(Tb);
  }
  VolumeRecord eval(double t) const {
    VolumeRecord r;
    const double s = sigma(t);
    const double phi = I * std::exp(-s * d) / (d * d);
    r.phi = Spectrum(float(phi));
    for (int k = 0; k < kVolumeAxes; ++k) {
      r.len[k] = float(1.0 / (s + 0.2));
      r.G1[k] = Spectrum(float(phi * (s + 2.0 / d) * (k == 0 ? 1.0 : 0.0)));
      r.G2[k] = Spectrum(0.0f);
    }
    return r;
  }
};

TEST(TemporalRecord, QuadraticSmokeWithinOnePercentInsideTheLifetime) {
  QuadraticSmoke smoke;
  smoke.axis = TimeAxis({0, 2, 4, 6, 8, 10, 12, 14, 16});
  LifetimeParams lp;
  lp.max_steps = 4;
  lp.rho = 0.005;
  auto eval = [&](double t) { return smoke.eval(t); };
  auto vis = [](const VolumeRecord&, double) { return true; };
  for (int ns = 0; ns < 5; ++ns) {
    const auto r = createTemporalRecord<VolumeRecord>(smoke.axis, ns, 0.0, lp, eval, vis, temporalFluenceError);
    EXPECT_GE(r.n_e, r.n_s + 2) << "the model should hold over more than one step";
    double worst_phi = 0, worst_len = 0, worst_g = 0;
    for (double t = r.t_s; t <= r.t_e; t += 0.05) {
      const VolumeRecord a = r.at(t), b = smoke.eval(t);
      worst_phi = std::max(worst_phi, std::fabs(photometric(a.phi) / photometric(b.phi) - 1));
      worst_len = std::max(worst_len, std::fabs(double(a.len[5]) / b.len[5] - 1));
      worst_g = std::max(worst_g, std::fabs(double(a.G1[0][20]) / b.G1[0][20] - 1));
    }
    EXPECT_LT(worst_phi, 0.01) << "record from T_" << ns << " to T_" << r.n_e;
    // The zone shape is interpolated by the same model but is not part of the photometric test (a
    // zone a little off changes which records blend, not the value): looser bound.
    EXPECT_LT(worst_len, 0.03);
    EXPECT_LT(worst_g, 0.01);
  }
}

TEST_P(LifetimeSearch, VisibilityShortensRecordsBehindTheObserver) {
  const TimeAxis ax({0, 1, 2, 3, 4, 5, 6, 7, 8});
  LifetimeParams lp = params();
  lp.max_steps = 5;
  auto eval = [](double) { return ScalarPayload{1.0}; };
  // The record is visible until the observer walks past it at t = 2.5.
  auto behind = [](const ScalarPayload&, double t) { return t <= 2.5; };
  TemporalRecordCost cost;
  const auto r = createTemporalRecord<ScalarPayload>(ax, 0, 0.0, lp, eval, behind, relErr, &cost);
  EXPECT_EQ(r.n_e, 2);
  EXPECT_EQ(cost.shortened_visibility, 3u);
  // Never seen again at all: kept for the one step it was created for.
  auto never = [](const ScalarPayload&, double) { return false; };
  EXPECT_EQ((createTemporalRecord<ScalarPayload>(ax, 3, 0.0, lp, eval, never, relErr).n_e), 4);
  EXPECT_EQ((createTemporalRecord<ScalarPayload>(ax, 0, 0.0, lp, eval, always, relErr).n_e), 5);
}

TEST_P(LifetimeSearch, PhotometryShortensAcrossALightSwitchingOn) {
  const TimeAxis ax({0, 1, 2, 3, 4, 5, 6, 7, 8});
  LifetimeParams lp = params();
  lp.max_steps = 4;
  lp.rho = 0.05;
  // A lamp switches on between T_2 and T_3 (ramp over [2.4, 2.6]) and doubles the irradiance.
  auto eval = [](double t) {
    const double u = std::clamp((t - 2.4) / 0.2, 0.0, 1.0);
    return ScalarPayload{1.0 + u * u * (3 - 2 * u)};
  };
  TemporalRecordCost cost;
  const auto r = createTemporalRecord<ScalarPayload>(ax, 0, 0.0, lp, eval, always, relErr, &cost);
  EXPECT_EQ(r.n_e, 2) << "the lifetime must stop before the switch";
  EXPECT_EQ(cost.shortened_photometry, 2u);
  for (double t = 0; t <= 2.0; t += 0.05) EXPECT_NEAR(r.at(t).v, eval(t).v, 1e-9);
  // After the switch the light is steady: full lifetime.
  EXPECT_EQ((createTemporalRecord<ScalarPayload>(ax, 3, 0.0, lp, eval, always, relErr).n_e), 7);
  // The record across the switch cannot be shorter than one step (it is needed there).
  EXPECT_EQ((createTemporalRecord<ScalarPayload>(ax, 2, 0.0, lp, eval, always, relErr).n_e), 3);
}

TEST(TemporalRecord, StaticAxisGivesOnePrimaryRecord) {
  LifetimeParams lp;
  int calls = 0;
  auto eval = [&](double) { ++calls; return ScalarPayload{2.0}; };
  TemporalRecordCost cost;
  const auto r = createTemporalRecord<ScalarPayload>(TimeAxis(), 0, 0.0, lp, eval, always, relErr, &cost);
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(cost.evaluations, 1u);
  EXPECT_TRUE(r.isConstant());
  EXPECT_EQ(r.fade(TimeAxis(), 123.0), 1.0);
  const auto r1 = createTemporalRecord<ScalarPayload>(TimeAxis({5.0}), 0, 0.0, lp, eval, always, relErr);
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(r1.fade(TimeAxis({5.0}), -10.0), 1.0);
}

TEST_P(LifetimeSearch, ExtensionByANewKeyframe) {
  TimeAxis ax({0, 1, 2});
  LifetimeParams lp = params();
  lp.max_steps = 4;
  lp.rho = 1e-6;
  auto eval = [](double t) { return ScalarPayload{1.0 + 0.5 * t + 0.1 * t * t}; };
  auto r = createTemporalRecord<ScalarPayload>(ax, 0, 0.0, lp, eval, always, relErr);
  EXPECT_EQ(r.n_e, 2);
  EXPECT_TRUE(r.open);
  ax.append(3);
  ax.append(4);
  ax.append(5);
  EXPECT_EQ(extendTemporalRecord(ax, r, lp, eval, always, relErr), 2);
  EXPECT_EQ(r.n_e, 4);
  EXPECT_FALSE(r.open);  // K_max reached
  for (double t = 0; t <= 4; t += 0.1) EXPECT_NEAR(r.at(t).v, eval(t).v, 1e-9);
  // A constant record created at the last keyframe becomes quadratic.
  TimeAxis ax2({0, 1});
  auto c = createTemporalRecord<ScalarPayload>(ax2, 1, 0.0, lp, eval, always, relErr);
  EXPECT_TRUE(c.isConstant());
  ax2.append(2);
  EXPECT_EQ(extendTemporalRecord(ax2, c, lp, eval, always, relErr), 1);
  EXPECT_NEAR(c.at(1.5).v, eval(1.5).v, 1e-9);
  // A step that fails the photometric test closes the record.
  TimeAxis ax3({0, 1});
  auto jump = [](double t) { return ScalarPayload{t < 1.5 ? 1.0 : 4.0}; };
  LifetimeParams lp3 = lp;
  lp3.rho = 0.05;
  auto j = createTemporalRecord<ScalarPayload>(ax3, 0, 0.0, lp3, jump, always, relErr);
  ax3.append(2);
  EXPECT_EQ(extendTemporalRecord(ax3, j, lp3, jump, always, relErr), 0);
  EXPECT_FALSE(j.open);
  EXPECT_EQ(j.n_e, 1);
}

}  // namespace
}  // namespace smokevis
