// The spatio-temporal cache with a toy record (value + linear spatial gradient, spherical zone of
// radius 1 m) over analytic light fields E(x, t): two passes, static degeneration, continuity of the
// rendered value across record hand-overs, lifetime adaptation to the observer and to a light
// switching on, incremental keyframes against building at once, and a new camera path.
#include "cache/spatiotemporal_cache.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

namespace smokevis {

struct ToyRecord {
  Vec3 p;
  double E = 0, g = 0;  // value and dE/dx at p
  float radius = 1.0f;
};
template <>
struct TemporalTraits<ToyRecord> {
  static ToyRecord combine(const ToyRecord& a, double ca, const ToyRecord& b, double cb, const ToyRecord& c,
                           double cc) {
    ToyRecord r = a;
    r.E = ca * a.E + cb * b.E + cc * c.E;
    r.g = ca * a.g + cb * b.g + cc * c.g;
    r.radius = float(std::max(1e-3, ca * a.radius + cb * b.radius + cc * c.radius));
    return r;
  }
};

namespace {

struct ToyPolicy {
  using Value = double;
  std::function<double(double x, double t)> field;
  std::function<bool(const ToyRecord&, double)> vis = [](const ToyRecord&, double) { return true; };
  bool use_gradient = true;
  mutable uint64_t evals = 0;

  ToyRecord evaluate(const Vec3& x, double t) const {
    ++evals;
    const double h = 1e-3;
    return {x, field(x.x, t), use_gradient ? (field(x.x + h, t) - field(x.x - h, t)) / (2 * h) : 0.0, 1.0f};
  }
  Vec3 position(const ToyRecord& r) const { return r.p; }
  bool visible(const ToyRecord& r, double t) const { return vis(r, t); }
  double error(const ToyRecord& a, const ToyRecord& b) const { return std::fabs(a.E - b.E) / std::fabs(b.E); }
  bool contribution(const ToyRecord& r, const Vec3& x, float* w, double* wv) const {
    const float d = length(x - r.p);
    if (!(d < r.radius)) return false;
    *w = d > 0 ? std::min(r.radius / d - 1.0f, 1e6f) : 1e6f;
    *wv = *w * (r.E + r.g * (x.x - r.p.x));
    return true;
  }
  Bounds3 bounds(const ToyRecord& r) const {
    Bounds3 b;
    b.expand(r.p - Vec3(r.radius, r.radius, r.radius));
    b.expand(r.p + Vec3(r.radius, r.radius, r.radius));
    return b;
  }
  bool isFinite(const ToyRecord& r) const { return std::isfinite(r.E) && std::isfinite(r.g); }
};

std::vector<Vec3> line(double x0, double x1, double step) {
  std::vector<Vec3> v;
  for (double x = x0; x <= x1 + 1e-9; x += step) v.emplace_back(float(x), 0.0f, 0.0f);
  return v;
}
std::vector<double> instants(double t0, double t1, double dt) {
  std::vector<double> v;
  for (double t = t0; t <= t1 + 1e-9; t += dt) v.push_back(t);
  return v;
}
std::vector<double> keys(int n) {
  std::vector<double> v;
  for (int i = 0; i < n; ++i) v.push_back(i);
  return v;
}
SpatioTemporalParams params(int K, double rho) {
  SpatioTemporalParams p;
  p.lifetime.max_steps = K;
  p.lifetime.rho = rho;
  p.cell_size = 1.0f;
  return p;
}

// Linear in x (the record gradient makes space exact), smooth in t.
double smooth(double x, double t) { return (1.0 + 0.1 * x) * (1.0 + 0.05 * t + 0.01 * t * t); }
double growing(double x, double t) { return (1.0 + 0.1 * x) * std::exp(0.3 * t); }

TEST(SpatioTemporalCache, StaticSceneIsThePlainCache) {
  ToyPolicy pol;
  pol.field = [](double x, double) { return 1.0 + 0.1 * x; };
  SpatioTemporalCache<ToyRecord> c(TimeAxis(), params(4, 0.01));
  const auto pts = line(0, 20, 0.25);
  const auto s0 = c.build({0.0}, [&](double) { return pts; }, pol);
  EXPECT_GT(s0.records_created, 5u);
  EXPECT_EQ(s0.evaluations, s0.records_created) << "one primary record per record: no temporal overhead";
  const auto s1 = c.build(instants(0.5, 5, 0.5), [&](double) { return pts; }, pol);
  EXPECT_EQ(s1.records_created, 0u);
  EXPECT_EQ(s1.evaluations, 0u);
  EXPECT_EQ(s1.records_reused, c.size());
  const auto snap = c.snapshot(3.0);
  for (const Vec3& x : pts) {
    double v = 0;
    ASSERT_TRUE(c.lookup(snap, x, pol, &v));
    EXPECT_NEAR(v, 1.0 + 0.1 * x.x, 1e-5);
  }
}

TEST(SpatioTemporalCache, TwoPassesReproduceAQuadraticTimeEvolution) {
  ToyPolicy pol;
  pol.field = smooth;
  SpatioTemporalCache<ToyRecord> c(TimeAxis(keys(9)), params(4, 0.01));
  const auto pts = line(0, 20, 0.25);
  const auto ts = instants(0, 8, 0.25);
  const auto st = c.build(ts, [&](double) { return pts; }, pol);
  EXPECT_EQ(st.evaluations, pol.evals);
  EXPECT_EQ(st.shortened_photometry, 0u);
  // Two generations of records (T_0 -> T_4, T_4 -> T_8) cover the 33 instants.
  for (size_t i = 0; i < c.size(); ++i) EXPECT_EQ(c.record(i).n_e - c.record(i).n_s, 4);
  const size_t per_generation = c.size() / 2;
  EXPECT_EQ(c.size(), 2 * per_generation);
  double worst = 0;
  for (double t : ts) {
    const auto snap = c.snapshot(t);
    for (const Vec3& x : pts) {
      double v = 0;
      ASSERT_TRUE(c.lookup(snap, x, pol, &v)) << x.x << " " << t;
      worst = std::max(worst, std::fabs(v / smooth(x.x, t) - 1));
    }
  }
  EXPECT_LT(worst, 1e-4);
}

TEST(SpatioTemporalCache, FadeKeepsRenderedValuesContinuous) {
  // No gradient: neighbouring records disagree by up to 0.1 * 2 m * f(t); with K = 1 records are
  // handed over at every keyframe. The fade spreads every hand-over over one keyframe step, so the
  // rendered value at a point changes per dt by at most dt * (|dE/dt| + 2 * spread / step).
  ToyPolicy pol;
  pol.field = smooth;
  pol.use_gradient = false;
  SpatioTemporalCache<ToyRecord> c(TimeAxis(keys(7)), params(1, 0.5));
  const auto pts = line(0, 20, 0.3);
  c.build(instants(0, 6, 0.5), [&](double) { return pts; }, pol);
  const double dt = 0.01;
  for (double xq : {3.1, 7.77, 12.4}) {
    const Vec3 x(float(xq), 0, 0);
    double prev = 0;
    for (double t = 0; t <= 6.0; t += dt) {
      double v = 0;
      ASSERT_TRUE(c.lookup(c.snapshot(t), x, pol, &v)) << t;
      const double f = 1.0 + 0.05 * t + 0.01 * t * t, dfdt = 0.05 + 0.02 * t;
      const double bound = dt * ((1.0 + 0.1 * xq) * dfdt + 2.0 * 0.2 * f) + 1e-6;
      if (t > 0) {
        EXPECT_LE(std::fabs(v - prev), bound) << "jump at x=" << xq << " t=" << t;
      }
      prev = v;
    }
  }
}

TEST(SpatioTemporalCache, VisibilityShortensRecordsBehindTheWalkingObserver) {
  // The observer walks along +x at 2 m/s and sees 6 m ahead; a record is visible at t iff it is
  // still in front of the observer.
  ToyPolicy pol;
  pol.field = smooth;
  auto obs = [](double t) { return 2.0 * t; };
  pol.vis = [&](const ToyRecord& r, double t) { return r.p.x >= obs(t); };
  const int K = 4;
  SpatioTemporalCache<ToyRecord> c(TimeAxis(keys(9)), params(K, 0.01));
  const auto st = c.build(instants(0, 8, 0.25), [&](double t) { return line(obs(t), obs(t) + 6, 0.25); }, pol);
  EXPECT_GT(st.shortened_visibility, 0u);
  int shortened = 0, full = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    const auto& r = c.record(i);
    const int kmax = std::min(r.n_s + K, 8);
    if (r.n_e < kmax) {
      ++shortened;
      EXPECT_LT(r.r_s.p.x, obs(r.n_e + 1)) << "shortened although visible one keyframe later";
    } else {
      ++full;
    }
    if (r.n_e > r.n_s + 1) {
      EXPECT_GE(r.r_s.p.x, obs(r.n_e)) << "kept alive for a view that never sees it";
    }
  }
  EXPECT_GT(shortened, 0);
  EXPECT_GT(full, 0);
}

TEST(SpatioTemporalCache, PhotometryShortensRecordsWhereALightSwitchesOn) {
  // A lamp near x = 10 switches on between T_2 and T_3; far from it the light is steady.
  ToyPolicy pol;
  pol.field = [](double x, double t) {
    const double u = std::clamp((t - 2.4) / 0.2, 0.0, 1.0);
    return smooth(x, t) + 5.0 * u * u * (3 - 2 * u) / (1.0 + std::pow(x - 10.0, 4));
  };
  SpatioTemporalCache<ToyRecord> c(TimeAxis(keys(9)), params(4, 0.05));
  const auto st = c.build(instants(0, 8, 0.25), [&](double) { return line(0, 20, 0.25); }, pol);
  EXPECT_GT(st.shortened_photometry, 0u);
  int near = 0, far = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    const auto& r = c.record(i);
    if (r.n_s != 0) continue;
    if (std::fabs(r.r_s.p.x - 10.0) < 1.0) {
      ++near;
      EXPECT_LE(r.n_e, 2) << "record at x=" << r.r_s.p.x << " lives across the switch";
    }
    if (r.r_s.p.x < 5.0 || r.r_s.p.x > 15.0) {
      ++far;
      EXPECT_EQ(r.n_e, 4) << "record at x=" << r.r_s.p.x << " shortened where the light is steady";
    }
  }
  EXPECT_GT(near, 0);
  EXPECT_GT(far, 0);
}

TEST(SpatioTemporalCache, AddingKeyframesMatchesBuildingAtOnceAndReusesRecords) {
  const double rho = 0.01;
  ToyPolicy pa, pb;
  pa.field = pb.field = growing;
  const auto pts = line(0, 20, 0.25);
  auto points = [&](double) { return pts; };
  // B: all nine keyframes at once.
  SpatioTemporalCache<ToyRecord> B(TimeAxis(keys(9)), params(4, rho));
  B.build(instants(0, 8, 0.25), points, pb);
  // A: five keyframes, then one more at a time, each followed by the study of its new instants.
  SpatioTemporalCache<ToyRecord> A(TimeAxis(keys(5)), params(4, rho));
  A.build(instants(0, 4, 0.25), points, pa);
  SpatioTemporalStats inc;
  for (int n = 5; n < 9; ++n) {
    inc.add(A.appendKeyframe(double(n), pa));
    inc.add(A.build(instants(n - 0.75, n, 0.25), points, pa));
  }
  EXPECT_GT(inc.records_extended, 0u);
  EXPECT_GT(inc.records_reused + inc.records_extended, inc.records_created)
      << "adding a keyframe should mostly reuse and extend";
  EXPECT_LE(A.size(), B.size() * 3 / 2 + 1);
  double worst_ab = 0, worst_a = 0, worst_b = 0;
  for (double t : instants(0, 8, 0.125)) {
    const auto sa = A.snapshot(t), sb = B.snapshot(t);
    for (const Vec3& x : pts) {
      double va = 0, vb = 0;
      ASSERT_TRUE(A.lookup(sa, x, pa, &va));
      ASSERT_TRUE(B.lookup(sb, x, pb, &vb));
      const double e = growing(x.x, t);
      worst_ab = std::max(worst_ab, std::fabs(va / vb - 1));
      worst_a = std::max(worst_a, std::fabs(va / e - 1));
      worst_b = std::max(worst_b, std::fabs(vb / e - 1));
    }
  }
  EXPECT_LT(worst_a, 2 * rho);
  EXPECT_LT(worst_b, 2 * rho);
  EXPECT_LT(worst_ab, 2 * rho);
}

TEST(SpatioTemporalCache, ExtrapolatingFadeZonesBeatsHoldingThem) {
  // Smoke thickening fast (exp(0.3 t): +35 % per keyframe step). Holding R_start / R_end in the
  // fade zones (the slides' "zones constantes") biases every hand-over by one step of change;
  // continuing the validated quadratic does not (docs/method.md).
  double worst[2] = {0, 0};
  for (int mode = 0; mode < 2; ++mode) {
    ToyPolicy pol;
    pol.field = growing;
    auto p = params(4, 0.01);
    p.lifetime.extrapolate_fades = mode == 1;
    SpatioTemporalCache<ToyRecord> c(TimeAxis(keys(9)), p);
    const auto pts = line(0, 20, 0.25);
    c.build(instants(0, 8, 0.25), [&](double) { return pts; }, pol);
    for (double t : instants(0, 8, 0.125)) {
      const auto snap = c.snapshot(t);
      for (const Vec3& x : pts) {
        double v = 0;
        ASSERT_TRUE(c.lookup(snap, x, pol, &v));
        worst[mode] = std::max(worst[mode], std::fabs(v / growing(x.x, t) - 1));
      }
    }
  }
  RecordProperty("worst_hold", std::to_string(worst[0]));
  RecordProperty("worst_extrapolate", std::to_string(worst[1]));
  std::printf("fade zones: worst relative error hold %.4f, extrapolate %.4f\n", worst[0], worst[1]);
  EXPECT_LT(worst[1], 0.02);
  EXPECT_GT(worst[0], 3 * worst[1]);
}

TEST(SpatioTemporalCache, NewCameraPathAddsRecordsOnlyWhereItSeesUncoveredRegions) {
  ToyPolicy pol;
  pol.field = smooth;
  SpatioTemporalCache<ToyRecord> c(TimeAxis(keys(9)), params(4, 0.01));
  const auto ts = instants(0, 8, 0.25);
  c.build(ts, [&](double) { return line(0, 20, 0.25); }, pol);
  const size_t before = c.size();
  const auto again = c.build(ts, [&](double) { return line(0, 20, 0.25); }, pol);
  EXPECT_EQ(again.records_created, 0u);
  EXPECT_EQ(again.records_reused, before);
  const auto st = c.build(ts, [&](double) { return line(15, 30, 0.25); }, pol);
  EXPECT_GT(st.records_created, 0u);
  EXPECT_GT(st.records_reused, 0u);
  for (size_t i = before; i < c.size(); ++i) EXPECT_GT(c.record(i).r_s.p.x, 19.0f);
}

}  // namespace
}  // namespace smokevis
