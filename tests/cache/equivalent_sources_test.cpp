// Equivalent sources in smoke (cache/equivalent_sources.h setSmoke): a direct source's transmittance
// is re-evaluated where the record's fits re-estimate the irradiance, so a surface record under an
// absorbing smoke layer follows the true irradiance away from x_R (Beer–Lambert along the new path).
#include "cache/equivalent_sources.h"

#include <gtest/gtest.h>

#include <cmath>

#include "cache/record_sampling.h"
#include "core/integrator.h"
#include "core/media.h"
#include "tests/common/test_scenes.h"

using namespace smokevis;
using namespace smokevis::testing;

namespace {
constexpr float kSigma = 0.8f;                  // absorbing slab 1 m <= y <= 2 m
constexpr float kLightY = 3.0f;
const Vec3 kUp{0, 1, 0};

// A black floor under an absorbing slab (albedo 0), lit from above it.
Scene floorUnderSmoke() {
  Scene s;
  const uint32_t black = addMaterial(s, 0.0f);
  s.addQuad({-10, 0, -10}, {-10, 0, 10}, {10, 0, 10}, {10, 0, -10}, black);
  Bounds3 slab;
  slab.expand({-10, 1, -10});
  slab.expand({10, 2, 10});
  auto m = Medium::homogeneousBox("slab", slab, kSigma);
  m->setAlbedo(Spectrum(0.0f));
  s.media.push_back(m);
  return s;
}

// The record's direct sources at p (gatherDirect, as AricCache::createRecord), with or without the
// transmittance re-evaluation.
EquivalentSources directSources(const Scene& s, const RayTracer& tracer, const Vec3& p, bool smoke) {
  const PathTracer pt(s, tracer, 0.0f);
  EquivalentSources eq(&s, &tracer);
  double var = 0;
  uint64_t rays = 0;
  gatherDirect(pt, s, p, kUp, 64, 7, recordStream(1, 1), &eq, &var, &rays);
  if (smoke) eq.setSmoke(&s.media, 0.0f, offsetRayOrigin(p, kUp));
  return eq;
}

double lux(const EquivalentSources& eq, const Vec3& P) {
  uint64_t rays = 0;
  return photometric(eq.evaluateVisible(P, kUp, nullptr, &rays));
}
}  // namespace

TEST(EquivalentSources, PointLightThroughAbsorbingSmokeFollowsBeerLambertAwayFromTheRecord) {
  Scene s = floorUnderSmoke();
  const double I = 100.0;
  addPointLight(s, {0, kLightY, 0}, I);
  RayTracer tracer(s);
  const Vec3 p{0.3f, 0.0f, 0.2f};
  const EquivalentSources eq = directSources(s, tracer, p, true), frozen = directSources(s, tracer, p, false);
  for (const float D : {0.0f, 0.5f, 1.0f, 2.0f, 3.0f}) {
    const Vec3 P = p + Vec3(D, 0, 0);
    const double d = std::sqrt(double(P.x * P.x + P.z * P.z) + kLightY * kLightY), c = kLightY / d;
    const double exact = I * c / (d * d) * std::exp(-kSigma * 1.0 / c);  // 1 m of smoke along 1/cos
    EXPECT_NEAR(lux(eq, P), exact, 0.005 * exact) << "D = " << D;
    if (D >= 2.0f) {
      EXPECT_GT(lux(frozen, P), 1.2 * exact) << "frozen tau must miss it, D = " << D;
    }
  }
}

TEST(EquivalentSources, AreaLightThroughSmokeOneTransmittancePerLightMatchesPerSample) {
  // A 0.6 m panel 3 m up: one representative point per light against each sample's own
  // transmittance tau(P, x_i) / tau(x_R, x_i), over 2.5 m of the floor.
  Scene s = floorUnderSmoke();
  const uint32_t black = 0;
  addAreaLightQuad(s, {-0.3f, kLightY, -0.3f}, {0.3f, kLightY, -0.3f}, {0.3f, kLightY, 0.3f}, {-0.3f, kLightY, 0.3f},
                   1000.0, black);
  RayTracer tracer(s);
  const Vec3 p{0.2f, 0.0f, 0.1f};
  const EquivalentSources eq = directSources(s, tracer, p, true);
  const Vec3 o = offsetRayOrigin(p, kUp);
  ASSERT_FALSE(eq.sources().empty());
  for (const float D : {0.5f, 1.5f, 2.5f}) {
    const Vec3 P = p + Vec3(D, 0, 0.5f * D);
    Spectrum per_sample(0.0f);
    for (const auto& src : eq.sources()) {
      const Spectrum r = exp((opticalDepth(s.media, o, src.pos, 0.0f) -
                              opticalDepth(s.media, offsetRayOrigin(P, kUp), src.pos, 0.0f)));
      per_sample += eq.term(src, P, kUp) * r;
    }
    const double want = photometric(per_sample);
    ASSERT_GT(want, 0);
    EXPECT_NEAR(lux(eq, P), want, 0.01 * want) << "D = " << D;
  }
}
