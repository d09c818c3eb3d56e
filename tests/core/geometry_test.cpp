#include "core/geometry.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "tests/common/test_scenes.h"

using namespace smokevis;
using namespace smokevis::testing;

namespace {
int32_t ulpDistance(float a, float b) {
  int32_t ia, ib;
  std::memcpy(&ia, &a, 4);
  std::memcpy(&ib, &b, 4);
  return std::abs(ia - ib);
}
}  // namespace

TEST(Geometry, IntersectsQuadWithBarycentricHitPoint) {
  Scene s;
  const uint32_t m = addMaterial(s, 0.5f);
  s.addQuad({-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}, m);
  RayTracer rt(s);
  SurfaceHit h;
  ASSERT_TRUE(rt.intersect(Ray{{0.25f, 0.5f, 2}, {0, 0, -1}, kInfinity}, &h));
  EXPECT_FLOAT_EQ(h.t, 2.0f);
  EXPECT_NEAR(h.p.x, 0.25f, 1e-6f);
  EXPECT_NEAR(h.p.y, 0.5f, 1e-6f);
  EXPECT_EQ(h.p.z, 0.0f);
  EXPECT_FLOAT_EQ(h.ng.z, 1.0f);
  EXPECT_EQ(h.material, m);
  EXPECT_EQ(h.light, -1);
  EXPECT_FALSE(rt.intersect(Ray{{0.25f, 0.5f, 2}, {0, 0, 1}, kInfinity}, &h));
  EXPECT_FALSE(rt.intersect(Ray{{0.25f, 0.5f, 2}, {0, 0, -1}, 1.5f}, &h));  // tmax honoured
  EXPECT_TRUE(rt.occluded(Ray{{0.25f, 0.5f, 2}, {0, 0, -1}, kInfinity}));
  EXPECT_FALSE(rt.occluded(Ray{{0.25f, 0.5f, 2}, {0, 0, -1}, 1.5f}));
  EXPECT_FALSE(rt.visible({0, 0, 1}, {0, 0, -1}));
  EXPECT_TRUE(rt.visible({0, 0, 1}, {3, 0, 1}));
}

TEST(Geometry, EmptySceneNeverHits) {
  Scene s;
  RayTracer rt(s);
  SurfaceHit h;
  EXPECT_FALSE(rt.intersect(Ray{{0, 0, 0}, {0, 0, 1}, kInfinity}, &h));
  EXPECT_FALSE(rt.occluded(Ray{{0, 0, 0}, {0, 0, 1}, kInfinity}));
}

TEST(Geometry, OffsetFollowsWaechterBinder) {
  // Near the origin: p + n / 65536.
  const Vec3 a = offsetRayOrigin({0.01f, 0, 0}, {0, 0, 1});
  EXPECT_EQ(a.x, 0.01f);
  EXPECT_FLOAT_EQ(a.z, 1.0f / 65536.0f);
  // Far from it: 256 ULPs along the normal component, sign-aware.
  const Vec3 b = offsetRayOrigin({1000.0f, -1000.0f, 5.0f}, {1, 0, 0});
  EXPECT_GT(b.x, 1000.0f);
  EXPECT_EQ(ulpDistance(b.x, 1000.0f), 256);
  EXPECT_EQ(b.y, -1000.0f);
  const Vec3 c = offsetRayOrigin({1000.0f, -1000.0f, 5.0f}, {0, -1, 0});
  EXPECT_LT(c.y, -1000.0f);
  EXPECT_EQ(ulpDistance(c.y, -1000.0f), 256);
}

namespace {
// Rays spawned from random points of a tilted triangle pair must never re-hit the surface they
// leave (same side) and must always hit a parallel surface just behind (other side).
void selfIntersectionCheck(const Vec3& origin, float size) {
  Scene s;
  const uint32_t m = addMaterial(s, 0.5f);
  const Vec3 u = normalize(Vec3{1, 0.3f, 0.2f}) * size, v = normalize(cross(Vec3{0.1f, 0.2f, 1}, u)) * size;
  const Vec3 n = normalize(cross(u, v));
  s.addQuad(origin - u - v, origin + u - v, origin + u + v, origin - u + v, m);
  RayTracer rt(s);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> U(0.0f, 1.0f);
  int self_hits = 0, misses = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec3 p = origin + u * (1.8f * U(rng) - 0.9f) + v * (1.8f * U(rng) - 0.9f);
    // Re-project p onto the triangle through a ray, as the path tracer does.
    SurfaceHit h;
    const Vec3 from = p + n * (0.5f * size);
    if (!rt.intersect(Ray{from, -n, kInfinity}, &h)) {
      ++misses;
      continue;
    }
    // Grazing and normal directions on the front side.
    const float c = 0.001f + 0.999f * U(rng);
    const float phi = 6.2831853f * U(rng);
    const Frame f = Frame::fromZ(n);
    const Vec3 d = f.fromLocal({std::sqrt(1 - c * c) * std::cos(phi), std::sqrt(1 - c * c) * std::sin(phi), c});
    SurfaceHit h2;
    if (rt.intersect(spawnRay(h.p, h.ng, d), &h2)) ++self_hits;
    // Towards the back (a single sheet): nothing to hit either.
    if (rt.occluded(spawnRay(h.p, h.ng, -d))) ++self_hits;
  }
  EXPECT_EQ(misses, 0);
  EXPECT_EQ(self_hits, 0);
}
}  // namespace

TEST(Geometry, NoSelfIntersectionNearOrigin) { selfIntersectionCheck({0.3f, -0.2f, 0.1f}, 1.0f); }
TEST(Geometry, NoSelfIntersectionAt1e5Metres) { selfIntersectionCheck({1.0e5f, -1.0e5f, 1.0e5f}, 10.0f); }
TEST(Geometry, NoSelfIntersectionAt1e5MetresSmallTriangle) { selfIntersectionCheck({1.0e5f, 2.0e4f, 30.0f}, 0.5f); }
