// Volume ARIC record: the 18 axes, the spherical triangulation and lookup, P' and the inside test,
// the weight at the boundary, ray-zone intervals, and the second-order axis model against the exact
// single-scattered radiance of a point light in a homogeneous medium.
#include "cache/volume_record.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace smokevis {
namespace {

Vec3 randomDir(std::mt19937& g) {
  std::normal_distribution<float> n(0.0f, 1.0f);
  for (;;) {
    Vec3 v(n(g), n(g), n(g));
    const float l = length(v);
    if (l > 1e-3f) return v / l;
  }
}

TEST(VolumeRecord, EighteenAxes) {
  int faces = 0, edges = 0;
  for (int k = 0; k < kVolumeAxes; ++k) {
    const Vec3 a = volumeAxis(k);
    EXPECT_NEAR(length(a), 1.0f, 1e-6f);
    int nz = (a.x != 0) + (a.y != 0) + (a.z != 0);
    if (nz == 1) ++faces;
    if (nz == 2) ++edges;
    EXPECT_TRUE(nz == 1 || nz == 2);
    for (int j = 0; j < k; ++j) EXPECT_LT(dot(a, volumeAxis(j)), 0.99f) << k << " " << j;
  }
  EXPECT_EQ(faces, 6);
  EXPECT_EQ(edges, 12);
  // Every axis is a corner of some triangle; corners of one triangle are neighbours (<= 60 deg).
  int used[kVolumeAxes] = {};
  for (int t = 0; t < kVolumeTriangles; ++t) {
    const int* c = volumeTriangleCorners(t);
    for (int i = 0; i < 3; ++i) {
      ++used[c[i]];
      EXPECT_GE(dot(volumeAxis(c[i]), volumeAxis(c[(i + 1) % 3])), 0.5f - 1e-6f);
    }
  }
  for (int k = 0; k < kVolumeAxes; ++k) EXPECT_EQ(used[k], k < 6 ? 4 : 6) << k;  // octahedron subdivided once
}

TEST(VolumeRecord, TriangleLookupAnyDirection) {
  std::mt19937 g(7);
  double solid[kVolumeTriangles] = {};
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const Vec3 u = randomDir(g);
    const int t = volumeTriangleOf(u);
    ASSERT_GE(t, 0);
    ASSERT_LT(t, kVolumeTriangles);
    float c[3];
    volumeTriangleCoords(t, u, c);
    const int* k = volumeTriangleCorners(t);
    Vec3 r;
    float s = 0;
    for (int j = 0; j < 3; ++j) {
      ASSERT_GE(c[j], -1e-5f) << "direction outside its triangle";
      r += volumeAxis(k[j]) * c[j];
      s += c[j];
    }
    EXPECT_NEAR(length(r - u), 0.0f, 1e-5f);
    // normalised barycentrics: >= 0, sum 1; no other triangle contains u strictly
    float len[kVolumeAxes];
    for (float& l : len) l = 1.0f;
    const VolumeZoneLocation loc = locateInVolumeZone(len, u * 0.5f);
    EXPECT_NEAR(loc.b[0] + loc.b[1] + loc.b[2], 1.0f, 1e-5f);
    for (float b : loc.b) EXPECT_GE(b, 0.0f);
    if (i < 5000)
      for (int t2 = 0; t2 < kVolumeTriangles; ++t2) {
        if (t2 == t) continue;
        float c2[3];
        volumeTriangleCoords(t2, u, c2);
        EXPECT_FALSE(c2[0] > 1e-4f && c2[1] > 1e-4f && c2[2] > 1e-4f) << "two triangles contain a direction";
      }
    solid[t] += 4.0 * M_PI / n;
  }
  // 8 octants x (3 congruent corner triangles + 1 central one): the corner ones have equal area.
  for (int oct = 0; oct < 8; ++oct) {
    double sum = 0;
    for (int s = 0; s < 4; ++s) sum += solid[oct * 4 + s];
    EXPECT_NEAR(sum, 4.0 * M_PI / 8.0, 0.03);
    EXPECT_NEAR(solid[oct * 4], solid[oct * 4 + 1], 0.03);
    EXPECT_NEAR(solid[oct * 4], solid[oct * 4 + 2], 0.03);
  }
  // The axes themselves and the triangle edges (ties) resolve to a triangle with them as corners.
  for (int k = 0; k < kVolumeAxes; ++k) {
    float len[kVolumeAxes];
    for (int j = 0; j < kVolumeAxes; ++j) len[j] = 1.0f + 0.1f * j;
    const VolumeZoneLocation loc = locateInVolumeZone(len, volumeAxis(k) * 0.25f);
    EXPECT_NEAR(loc.rpp, len[k], 1e-4f * len[k]) << k;
  }
}

TEST(VolumeRecord, BoundaryPointInsideTestAndWeight) {
  std::mt19937 g(11);
  std::uniform_real_distribution<float> U(0.2f, 3.0f);
  for (int rec = 0; rec < 50; ++rec) {
    VolumeRecord R;
    R.p = Vec3(U(g), -U(g), U(g));
    for (float& l : R.len) l = U(g);
    R.phi = Spectrum(1.0f);
    for (int i = 0; i < 200; ++i) {
      const Vec3 u = randomDir(g);
      const VolumeZoneLocation loc = locate(R, R.p + u);
      // P' = x_R + |RP'| u is the barycentric combination of the three axis end points.
      Vec3 pp;
      for (int j = 0; j < 3; ++j) pp += (R.p + volumeAxis(loc.k[j]) * R.len[loc.k[j]]) * loc.b[j];
      EXPECT_NEAR(length(pp - (R.p + u * loc.rpp)), 0.0f, 1e-4f * (1 + loc.rpp));
      // |RP'| lies between the smallest and largest corner length (flat triangle, corners <= 60 deg).
      const float lo = std::min({R.len[loc.k[0]], R.len[loc.k[1]], R.len[loc.k[2]]});
      const float hi = std::max({R.len[loc.k[0]], R.len[loc.k[1]], R.len[loc.k[2]]});
      EXPECT_GE(loc.rpp, 0.5f * lo);
      EXPECT_LE(loc.rpp, hi * 1.0001f);
      // Inside iff |RP| < |RP'|, weight -> 0 at the boundary, decreasing outwards.
      float w, wprev = 2 * kVolumeMaxWeight;
      Spectrum wv;
      for (float s : {0.1f, 0.5f, 0.9f, 0.999f}) {
        ASSERT_TRUE(volumeContribution(R, R.p + u * (s * loc.rpp), &w, &wv)) << s;
        EXPECT_LT(w, wprev);
        wprev = w;
      }
      EXPECT_LT(wprev, 2e-3f);
      EXPECT_FALSE(volumeContribution(R, R.p + u * (1.001f * loc.rpp), &w, &wv));
    }
    // The index box holds the zone.
    const Bounds3 b = R.bounds();
    for (int i = 0; i < 100; ++i) {
      const Vec3 u = randomDir(g);
      const VolumeZoneLocation loc = locate(R, R.p + u);
      EXPECT_TRUE(b.contains(R.p + u * (0.999f * loc.rpp)));
    }
  }
}

// The render's lookup (zoneFraction: no |RP| needed to reject) agrees with the zone location:
// s = |RP| / |RP'|, the same corner axes and barycentrics, the weight |RP'|/|RP| - 1 and the model;
// |RP'| never exceeds the largest axis length (the render's ball test before the zone test).
TEST(VolumeRecord, ZoneFractionAgreesWithTheZoneLocation) {
  std::mt19937 g(17);
  std::uniform_real_distribution<float> U(0.2f, 3.0f), S(0.05f, 1.6f);
  for (int rec = 0; rec < 40; ++rec) {
    VolumeRecord R;
    R.p = Vec3(U(g), -U(g), U(g));
    for (float& l : R.len) l = U(g);
    R.spherical = rec % 4 == 3;
    if (R.spherical)
      for (float& l : R.len) l = R.len[0];
    for (int b = 0; b < kSpectrumBands; ++b) R.phi[b] = 1.0f + 0.01f * float(b);
    for (int k = 0; k < kVolumeAxes; ++k) {
      R.G1[k] = Spectrum(0.1f * float(k % 5) - 0.2f);
      R.G2[k] = Spectrum(0.05f * float(k % 3));
    }
    for (int i = 0; i < 300; ++i) {
      const Vec3 d = randomDir(g) * S(g) * R.maxLength();
      const VolumeZoneLocation loc = locate(R, R.p + d);
      const VolumeZoneFraction f = zoneFraction(R, d);
      EXPECT_NEAR(f.s, loc.rp / loc.rpp, 1e-5f * (1 + f.s));
      EXPECT_LE(loc.rpp, R.maxLength() * 1.00001f);
      for (int j = 0; j < 3; ++j) {
        EXPECT_EQ(f.k[j], loc.k[j]);
        EXPECT_NEAR(f.b[j], loc.b[j], 1e-5f);
      }
      float w;
      Spectrum wv;
      const bool in = volumeContribution(R, R.p + d, &w, &wv);
      EXPECT_EQ(in, f.s < 1.0f) << f.s;
      if (in && f.s < 0.999f) {
        EXPECT_NEAR(w, loc.rpp / loc.rp - 1.0f, 1e-4f * (1 + w));
        const Spectrum v = volumeExtrapolate(R, R.p + d);
        for (int b = 0; b < kSpectrumBands; b += 10) EXPECT_NEAR(wv[b] / w, v[b], 1e-4f * (1 + v[b]));
      }
    }
    // At x_R itself: the record's own value at the capped weight.
    const VolumeZoneFraction f0 = zoneFraction(R, Vec3(0, 0, 0));
    EXPECT_EQ(f0.s, 0.0f);
    float w;
    Spectrum wv;
    ASSERT_TRUE(volumeContribution(R, R.p, &w, &wv));
    EXPECT_EQ(w, kVolumeMaxWeight);
    for (int b = 0; b < kSpectrumBands; ++b) EXPECT_NEAR(wv[b] / w, R.phi[b], 1e-6f);
  }
}

TEST(VolumeRecord, SphericalBaseline) {
  VolumeRecord R;
  R.spherical = true;
  for (float& l : R.len) l = 2.0f;
  std::mt19937 g(3);
  for (int i = 0; i < 100; ++i) {
    const Vec3 u = randomDir(g);
    EXPECT_NEAR(locate(R, R.p + u).rpp, 2.0f, 1e-6f);
    float w;
    Spectrum wv;
    EXPECT_TRUE(volumeContribution(R, R.p + u * 1.99f, &w, &wv));
    EXPECT_FALSE(volumeContribution(R, R.p + u * 2.01f, &w, &wv));
  }
}

TEST(VolumeRecord, RayZoneIntervalsMatchInsideTest) {
  std::mt19937 g(5);
  std::uniform_real_distribution<float> U(0.3f, 2.5f), S(-3.0f, 3.0f);
  int hits = 0;
  for (int rec = 0; rec < 40; ++rec) {
    VolumeRecord R;
    R.p = Vec3(S(g), S(g), S(g));
    R.spherical = rec % 5 == 4;
    for (float& l : R.len) l = R.spherical ? 1.5f : U(g);
    for (int r = 0; r < 40; ++r) {
      Ray ray;
      ray.o = R.p + Vec3(S(g), S(g), S(g));
      ray.d = normalize(R.p + randomDir(g) * 0.8f - ray.o);
      float t0[8], t1[8];
      const int n = zoneIntervals(R, ray, 0.0f, 10.0f, t0, t1, 8);
      hits += n > 0;
      int bad = 0;
      for (int i = 0; i <= 2000; ++i) {
        const float t = 10.0f * i / 2000.0f;
        const VolumeZoneLocation loc = locate(R, ray.at(t));
        bool in_iv = false;
        for (int j = 0; j < n; ++j) in_iv |= t >= t0[j] && t <= t1[j];
        const float margin = std::fabs(loc.rp - loc.rpp);
        if (margin > 1e-3f && in_iv != loc.inside()) ++bad;
      }
      EXPECT_EQ(bad, 0);
      for (int j = 0; j + 1 < n; ++j) EXPECT_LT(t1[j], t0[j + 1]);
    }
  }
  EXPECT_GT(hits, 1000);
}

// Point light I in a homogeneous medium (spectral sigma_t): the exact single-scattered radiance
// L_s(P) = sigma_s/(4 pi) I exp(-sigma_t |P - x_l|) / |P - x_l|^2. The fitted second-order axis
// model, with the light as the record's (direct) equivalent source attenuated by tau, must match it
// within 1% along every axis over the length it keeps.
TEST(VolumeRecord, SecondOrderGradientsMatchSingleScatteringAlongAxes) {
  const Vec3 light(1.2f, 0.7f, -0.4f);
  Spectrum sigma_t, sigma_s, I;
  for (int b = 0; b < kSpectrumBands; ++b) {
    sigma_t[b] = 0.45f * std::pow(bandCenter(b) / 633.0f, -1.0f);  // smoke-like lambda^-1
    sigma_s[b] = 0.5f * sigma_t[b];
    I[b] = 0.01f * (1.0f + 0.5f * std::sin(0.2f * b));
  }
  auto exact_phi = [&](const Vec3& P) {
    const float d = distance(P, light);
    return I * exp(sigma_t * (-d)) / (d * d);
  };
  std::vector<VolumeSource> src(1);
  src[0].pos = light;
  src[0].I = I;
  auto eq_phi = [&](const Vec3& P) {  // equivalent sources with V_Tr = tau (nothing occludes)
    Spectrum s(0.0f);
    for (const auto& e : src) {
      const float d = distance(P, e.pos);
      s += e.I * exp(sigma_t * (-d)) / (d * d);
    }
    return s;
  };
  for (const Vec3 xr : {Vec3(0, 0, 0), Vec3(-1.5f, 2.0f, 0.5f)}) {
    VolumeRecord R;
    R.p = xr;
    R.phi = eq_phi(xr);
    VolumeFitParams fp;
    fp.rho = 0.01f;
    fp.samples = 8;
    fp.min_length = 0.01f;
    int cut = 0;
    for (int k = 0; k < kVolumeAxes; ++k) {
      const Vec3 a = volumeAxis(k);
      const VolumeAxisFit f = fitVolumeAxis(
          R.phi, 3.0f, fp, [&](float D) { return eq_phi(xr + a * D); }, [&](float) { return 0.45f; });
      R.len[k] = f.length;
      R.G1[k] = f.G1;
      R.G2[k] = f.G2;
      cut += f.cut_light;
      EXPECT_FALSE(f.cut_medium);
      EXPECT_GT(f.length, 0.05f) << k;
    }
    EXPECT_GT(cut, 0);  // the axes towards the light are shortened
    ASSERT_TRUE(R.isFinite());
    double worst = 0;
    for (int k = 0; k < kVolumeAxes; ++k)
      for (int i = 1; i <= 64; ++i) {
        const Vec3 P = xr + volumeAxis(k) * (R.len[k] * i / 64.0f);
        const Spectrum model = sigma_s * volumeExtrapolate(R, P) * kInv4Pi;
        const Spectrum ref = sigma_s * exact_phi(P) * kInv4Pi;
        const double e = std::fabs(photometric(model) - photometric(ref)) / photometric(ref);
        worst = std::max(worst, e);
        for (int b = 0; b < kSpectrumBands; b += 10)
          EXPECT_NEAR(model[b], ref[b], 0.015 * ref[b]) << "axis " << k << " band " << b;
      }
    EXPECT_LT(worst, 0.01) << "record at " << xr.x;
    // Between the axes (inside the triangles of the zone), where the model blends the three
    // corner axes' models with P's barycentrics.
    std::mt19937 g(5);
    double worst_between = 0;
    for (int i = 0; i < 2000; ++i) {
      const Vec3 u = randomDir(g);
      const float reach = locate(R, xr + u).rpp;
      const Vec3 P = xr + u * (0.98f * reach * float(i % 10 + 1) / 10.0f);
      const double m = photometric(volumeExtrapolate(R, P)), e = photometric(exact_phi(P));
      worst_between = std::max(worst_between, std::fabs(m - e) / e);
    }
    // No rho test looks between the axes, and the cross terms of the second order are not in the
    // model; the blend takes each corner's model at P's own coordinates on the corner axes
    // (exact for a linear field, test below). With the slide's common D = |RP|: 11.6 % and 12.6 %.
    EXPECT_LT(worst_between, 0.08) << "record at " << xr.x;
  }
}

// The blend of an adaptive record's three corner axes' models is exact for a linear field
// phi + g.RP (any axis lengths), inside every triangle of the zone.
TEST(VolumeRecord, BlendIsExactForALinearField) {
  std::mt19937 g(11);
  std::uniform_real_distribution<float> U(0.2f, 1.5f), S(0.05f, 0.99f);
  for (int rec = 0; rec < 3; ++rec) {
    VolumeRecord R;
    R.p = Vec3(0.3f, -0.2f, 1.0f);
    for (float& l : R.len) l = U(g);
    R.phi = Spectrum(2.0f);
    const Vec3 grad(0.4f, -0.7f, 0.5f);  // phi + g.RP > 0 over the zone (the value is clamped >= 0)
    for (int k = 0; k < kVolumeAxes; ++k) {
      R.G1[k] = Spectrum(dot(grad, volumeAxis(k)));
      R.G2[k] = Spectrum(0.0f);
    }
    for (int i = 0; i < 500; ++i) {
      const Vec3 u = randomDir(g);
      const Vec3 d = u * (S(g) * locate(R, R.p + u).rpp);
      EXPECT_NEAR(volumeExtrapolate(R, R.p + d)[7], 2.0f + dot(grad, d), 1e-4f) << "record " << rec;
    }
  }
}

TEST(VolumeRecord, MediumVariationCutsAxis) {
  VolumeFitParams fp;
  fp.rho = 0.1f;
  fp.medium_variation = 0.5f;
  // density doubles at D = 1: the axis must end before it.
  const VolumeAxisFit f = fitVolumeAxis(
      Spectrum(1.0f), 4.0f, fp, [](float) { return Spectrum(1.0f); }, [](float D) { return D < 1.0f ? 1.0f : 3.0f; });
  EXPECT_TRUE(f.cut_medium);
  EXPECT_LE(f.length, 1.0f);
  EXPECT_GT(f.length, 0.4f);
}

// A shortened axis's refit takes the previous pass's values where its points coincide (the new
// length is one of them): no distance is evaluated twice, and the fit is the one of fresh values.
TEST(VolumeRecord, RefitReusesThePreviousPassesCoincidentPoints) {
  VolumeFitParams fp;
  fp.rho = 0.05f;
  fp.samples = 6;
  fp.medium_variation = 0;
  auto phi = [](float D) { return Spectrum(1.0f + (D > 1.5f ? 4.0f * (D - 1.5f) * (D - 1.5f) * (D - 1.5f) : 0.0f)); };
  std::vector<float> calls;
  const VolumeAxisFit f = fitVolumeAxis(
      Spectrum(1.0f), 6.0f, fp,
      [&](float D) {
        calls.push_back(D);
        return phi(D);
      },
      [](float) { return 1.0f; });
  ASSERT_TRUE(f.cut_light);
  EXPECT_LT(f.length, 6.0f);
  EXPECT_EQ(f.evaluations, int(calls.size()));
  for (size_t i = 0; i < calls.size(); ++i)
    for (size_t j = 0; j < i; ++j) EXPECT_GT(std::fabs(calls[i] - calls[j]), 1e-4f) << calls[i] << " twice";
  float D[6];
  Spectrum F[6], G1, G2;
  for (int j = 0; j < 6; ++j) {
    D[j] = f.length * float(j + 1) / 6.0f;
    F[j] = phi(D[j]);
  }
  fitSecondOrder(Spectrum(1.0f), D, F, 6, &G1, &G2);
  EXPECT_NEAR(f.G1[0], G1[0], 1e-4f * (std::fabs(G1[0]) + 1e-3f));
  EXPECT_NEAR(f.G2[0], G2[0], 1e-4f * (std::fabs(G2[0]) + 1e-3f));
}

}  // namespace
}  // namespace smokevis
