#include "core/majorant_grid.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/media.h"
#include "tests/core/media_test_util.h"

using namespace smokevis;
using smokevis::testing::makeGrid;

namespace {
// A lumpy field with empty regions: blobs of very different density.
float lumpy(const openvdb::Vec3d& p, double phase) {
  const double a = std::sin(3.1 * p.x() + phase) * std::cos(2.3 * p.y()) * std::sin(1.7 * p.z() + 0.3);
  return a > 0.2 ? float(40 * (a - 0.2) * (a - 0.2) + (p.x() > 1.0 ? 3.0 : 0.0)) : 0.0f;
}
std::shared_ptr<Medium> lumpyMedium(int super_voxel) {
  auto m = Medium::heterogeneous("lumpy", DensityQuantity::Extinction);
  m->setMajorantSuperVoxel(super_voxel);
  for (int k = 0; k < 3; ++k) {
    MediumKeyframe kf;
    kf.time = 10.0f * k;
    kf.grid = makeGrid(24, 12, 16, 0.1, {-0.3, 0.1, -0.5}, [k](const openvdb::Vec3d& p) { return lumpy(p, 0.9 * k); });
    kf.source = "mem";
    m->addKeyframe(kf);
  }
  m->setSpectralExponent(1.0f);
  return m;
}
}  // namespace

TEST(MajorantGrid, StampRaisesOverlappingCellsOnly) {
  MajorantGrid g(Bounds3{{0, 0, 0}, {4, 4, 4}}, 4, 4, 4);
  const int l = g.addLayer(0.0f);
  g.stamp(l, Bounds3{{1.2f, 1.2f, 1.2f}, {1.8f, 2.5f, 1.5f}}, 7.0f);
  EXPECT_FLOAT_EQ(g.value(l, l, 0, 1, 1, 1), 7.0f);
  EXPECT_FLOAT_EQ(g.value(l, l, 0, 1, 2, 1), 7.0f);
  EXPECT_FLOAT_EQ(g.value(l, l, 0, 0, 1, 1), 0.0f);
  EXPECT_FLOAT_EQ(g.value(l, l, 0, 1, 3, 1), 0.0f);
}

TEST(MajorantGrid, NeverBelowTheFieldAtManyPointsAndTimes) {
  auto m = lumpyMedium(4);
  const MajorantGrid& g = *m->majorantGrid();
  EXPECT_GT(g.resolution(0), 1);
  TrackingRng rng(42);
  const Bounds3 b = m->bounds();
  int nonzero = 0;
  for (int i = 0; i < 200000; ++i) {
    const Vec3 p = b.lo + b.diagonal() * Vec3(rng.uniform(), rng.uniform(), rng.uniform());
    const float t = -5.0f + 30.0f * rng.uniform();
    int i0, i1;
    float w;
    m->keyframeBlend(t, &i0, &i1, &w);
    int x, y, z;
    g.cellOf(p, &x, &y, &z);
    const float sigma = m->referenceExtinction(p, t);
    nonzero += sigma > 0;
    ASSERT_GE(g.value(i0, i1, w, x, y, z), sigma) << "p=(" << p.x << "," << p.y << "," << p.z << ") t=" << t;
  }
  EXPECT_GT(nonzero, 10000);
}

TEST(MajorantGrid, DdaSegmentsTileTheRayAndBoundTheField) {
  auto m = lumpyMedium(4);
  TrackingRng rng(9);
  const Bounds3 b = m->bounds();
  for (int r = 0; r < 300; ++r) {
    const Vec3 o = b.center() + Vec3(rng.uniform() - 0.5f, rng.uniform() - 0.5f, rng.uniform() - 0.5f) * 6.0f;
    const Vec3 target = b.lo + b.diagonal() * Vec3(rng.uniform(), rng.uniform(), rng.uniform());
    const Ray ray{o, normalize(target - o)};
    const float time = 25.0f * rng.uniform();
    float t0[Medium::kMaxIntervals], t1[Medium::kMaxIntervals];
    const int n = m->regionIntervals(ray, 100.0f, t0, t1);
    MajorantIterator it(*m, ray, 100.0f, time);
    MajorantSegment seg;
    float covered = 0, last = n ? t0[0] : 0;
    while (it.next(&seg)) {
      EXPECT_NEAR(seg.t0, last, 1e-4f);
      EXPECT_GT(seg.t1, seg.t0);
      covered += seg.t1 - seg.t0;
      last = seg.t1;
      for (int k = 0; k < 8; ++k) {  // the field (spectral max) never exceeds the segment majorant
        const float t = seg.t0 + (seg.t1 - seg.t0) * rng.uniform();
        ASSERT_GE(seg.sigma_maj * (1 + 1e-5f), m->referenceExtinction(ray.at(t), time) * m->shapeMax());
      }
    }
    float expect = 0;
    for (int i = 0; i < n; ++i) expect += t1[i] - t0[i];
    EXPECT_NEAR(covered, expect, 1e-3f);
  }
}

TEST(MajorantGrid, GlobalMajorantIsOneCell) {
  auto m = lumpyMedium(0);
  EXPECT_EQ(m->majorantGrid()->resolution(0), 1);
  EXPECT_EQ(m->majorantGrid()->resolution(2), 1);
}
