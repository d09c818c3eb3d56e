// Physics validations of participating media and the volumetric path tracer (core/volpath.h)
// against analytic results (literature.md section 4.2): Beer-Lambert (homogeneous and a VDB
// linear-gradient slab), furnaces (surface, albedo-1 medium, albedo-0.5 emitting medium), single
// scattering from a point light against quadrature, chromatic transmittance per band, determinism
// across thread counts, and robustness at extreme extinction.
#include <gtest/gtest.h>

#include <cmath>

#include "core/geometry.h"
#include "core/majorant_grid.h"
#include "core/media.h"
#include "core/sampler.h"
#include "core/volpath.h"
#include "tests/common/test_scenes.h"
#include "tests/core/media_test_util.h"

using namespace smokevis;
using namespace smokevis::testing;

namespace {

// Mean and standard error per band of `n` estimates of Li along `ray`.
struct Estimate {
  Spectrum mean, stderr_;
};
Estimate estimateLi(const VolPathTracer& pt, const std::function<Ray(Sampler&)>& ray_of, int n, uint64_t seed = 1) {
  Sampler sampler(seed);
  std::array<double, kSpectrumBands> s{}, s2{};
  uint64_t rays = 0;
  for (int i = 0; i < n; ++i) {
    sampler.startStream(7, uint32_t(i));
    const Ray r = ray_of(sampler);
    sampler.setDimension(2);
    const Spectrum L = pt.Li(r, sampler, &rays);
    for (int b = 0; b < kSpectrumBands; ++b) {
      s[b] += L[b];
      s2[b] += double(L[b]) * L[b];
    }
  }
  Estimate e;
  for (int b = 0; b < kSpectrumBands; ++b) {
    const double m = s[b] / n;
    e.mean[b] = float(m);
    e.stderr_[b] = float(std::sqrt(std::max(0.0, s2[b] / n - m * m) / n));
  }
  return e;
}

Spectrum wavySpectrum(float base, float amp) {
  Spectrum s;
  for (int b = 0; b < kSpectrumBands; ++b) s[b] = base * (1.0f + amp * std::sin(0.37f * float(b)));
  return s;
}

// Black scene with an emitter quad of radiance L0 at z = 3 facing -z, covering the view.
Scene emitterScene(const Spectrum& L0) {
  Scene s;
  const uint32_t black = addMaterial(s, 0.0f, "black");
  Light l;
  l.kind = LightKind::Area;
  l.name = "panel";
  l.spectrum = L0;
  l.tri_begin = s.addQuad({-3, -3, 3}, {-3, 3, 3}, {3, 3, 3}, {3, -3, 3}, black, 0);
  l.tri_count = 2;
  l.area = 36;
  s.lights.push_back(l);
  return s;
}

// Closed unit box, every wall emitting L_e and reflecting rho (inward).
Scene furnaceBox(const Spectrum& Le, const Spectrum& rho) {
  Scene s;
  s.materials.push_back(Material{"wall", rho});
  Scene tmp;
  addClosedBox(tmp, {0, 0, 0}, {1, 1, 1}, 0);
  for (size_t q = 0; q < tmp.mesh.triangles.size(); q += 2) {
    Light l;
    l.kind = LightKind::Area;
    l.name = "wall";
    l.spectrum = Le;
    const int32_t id = int32_t(s.lights.size());
    std::vector<Vec3> p;
    for (int k : {0, 1, 2}) p.push_back(tmp.mesh.positions[tmp.mesh.triangles[q].v[k]]);
    p.push_back(tmp.mesh.positions[tmp.mesh.triangles[q + 1].v[2]]);
    l.tri_begin = s.addQuad(p[0], p[1], p[2], p[3], 0, id);
    l.tri_count = 2;
    l.area = s.mesh.area(l.tri_begin) + s.mesh.area(l.tri_begin + 1);
    s.lights.push_back(l);
  }
  return s;
}

Ray randomRayInBox(Sampler& s) {
  const Vec2 a = s.get2D(), b = s.get2D();
  const float z = 1 - 2 * a.x, r = std::sqrt(std::max(0.0f, 1 - z * z)), phi = 2 * kPi * a.y;
  return Ray{Vec3(0.2f + 0.6f * b.x, 0.2f + 0.6f * b.y, 0.5f), Vec3(r * std::cos(phi), r * std::sin(phi), z)};
}

void expectPerBand(const Estimate& e, const Spectrum& ref, double rel, const std::string& what) {
  SCOPED_TRACE(what);
  for (int b = 0; b < kSpectrumBands; ++b) {
    ASSERT_NEAR(e.mean[b], ref[b], rel * ref[b]) << "band " << bandCenter(b) << " nm, stderr " << e.stderr_[b];
    ASSERT_LE(e.stderr_[b], 0.4 * rel * ref[b]) << "band " << bandCenter(b) << ": too noisy for the check";
  }
}

}  // namespace

TEST(MediaValidation, BeerLambertHomogeneousSlab) {
  const Spectrum L0 = wavySpectrum(0.02f, 0.3f);
  for (double tau : {0.1, 0.5, 1.0, 2.0, 5.0}) {
    Scene s = emitterScene(L0);
    auto m = Medium::homogeneousBox("slab", Bounds3{{-5, -5, 1}, {5, 5, 2}}, float(tau));
    s.media.push_back(m);
    RayTracer tracer(s);
    const VolPathTracer pt(s, tracer, 0);
    const Estimate e = estimateLi(pt, [](Sampler&) { return Ray{{0.1f, -0.2f, 0}, {0, 0, 1}}; }, 64);
    expectPerBand(e, L0 * float(std::exp(-tau)), 0.005, "tau " + std::to_string(tau));
  }
}

TEST(MediaValidation, BeerLambertLinearGradientSlabFromVdb) {
  // Voxel centres z_k = 1 + (k + 1/2) h, k = 0..19, h = 0.05; sigma(z_k) = a + b (z_k - 1). Trilinear
  // reconstruction is exact between the first and last centres and ramps to 0 over one voxel beyond
  // them, so the optical depth along z is (sigma_0 + sigma_19)/2 * 20 h = a + b/2 exactly.
  const std::string dir = tempDir("beer_lambert_vdb");
  const Spectrum L0 = wavySpectrum(0.02f, 0.3f);
  for (double scale : {0.1, 0.5, 1.5}) {
    const double a = 0.4 * scale, b = 1.2 * scale;
    auto g = makeGrid(8, 8, 20, 0.05, {-0.2, -0.2, 1.0}, [&](const openvdb::Vec3d& p) { return float(a + b * (p.z() - 1)); });
    const std::string f = dir + "/ramp.vdb";
    writeGrids(f, {g});
    Scene s = emitterScene(L0);
    auto m = Medium::heterogeneous("ramp", DensityQuantity::Extinction);
    m->addKeyframe(Medium::readKeyframe(f, "extinction", 0));
    s.media.push_back(m);
    RayTracer tracer(s);
    const VolPathTracer pt(s, tracer, 0);
    const double tau = a + b / 2;
    const Estimate e = estimateLi(pt, [](Sampler&) { return Ray{{0.0f, 0.0f, 0}, {0, 0, 1}}; }, 1000000);
    expectPerBand(e, L0 * float(std::exp(-tau)), 0.005, "tau " + std::to_string(tau));
  }
}

TEST(MediaValidation, ChromaticTransmittancePerBand) {
  // Spectral tracking (scattering medium, so it is tracked): E[beta 1{escaped}] = exp(-sigma(lambda) d).
  auto m = Medium::homogeneousBox("chroma", Bounds3{{-1, -1, 0}, {1, 1, 1.2f}}, 1.0f);
  m->setSpectralExponent(2.0f, 550.0f);
  m->setAlbedo(Spectrum(0.7f));
  const MediaList media{m};
  TrackingRng rng(17);
  std::array<double, kSpectrumBands> acc{};
  const int n = 400000;
  for (int i = 0; i < n; ++i) {
    Spectrum beta(1.0f), L(0.0f);
    const MediumEvent e = sampleFreeFlight(media, Ray{{0, 0, -1}, {0, 0, 1}}, 5.0f, 0, rng, beta, L);
    if (e.kind == MediumEvent::Escaped)
      for (int b = 0; b < kSpectrumBands; ++b) acc[b] += beta[b];
  }
  for (int b = 0; b < kSpectrumBands; ++b) {
    const double T = std::exp(-1.2 * m->extinctionShape()[b]);
    EXPECT_NEAR(acc[b] / n, T, 0.015 * T) << bandCenter(b) << " nm";
  }
  // Ratio tracking through a chromatic grid, every band.
  auto g = makeGrid(10, 10, 10, 0.1, {-0.5, -0.5, 0}, [](const openvdb::Vec3d&) { return 1.5f; });
  auto mg = Medium::heterogeneous("chroma-grid", DensityQuantity::Extinction);
  mg->addKeyframe(MediumKeyframe{0, g, "mem"});
  mg->setSpectralExponent(1.0f, 633.0f);
  std::array<double, kSpectrumBands> acc2{};
  const int n2 = 20000;
  for (int i = 0; i < n2; ++i) {
    const Spectrum T = transmittance({mg}, {0, 0, 0.05f}, {0, 0, 0.95f}, 0, rng);
    for (int b = 0; b < kSpectrumBands; ++b) acc2[b] += T[b];
  }
  for (int b = 0; b < kSpectrumBands; ++b) {
    const double T = std::exp(-1.5 * 0.9 * mg->extinctionShape()[b]);
    EXPECT_NEAR(acc2[b] / n2, T, 0.01 * T) << bandCenter(b) << " nm";
  }
}

TEST(MediaValidation, FurnaceSurfaceAndMedia) {
  const Spectrum Le = wavySpectrum(0.01f, 0.4f);
  Spectrum rho;
  for (int b = 0; b < kSpectrumBands; ++b) rho[b] = 0.3f + 0.4f * float(b) / 40.0f;
  const Spectrum Leq = Le / (Spectrum(1.0f) - rho);
  const int n = 320000;
  {
    Scene s = furnaceBox(Le, rho);
    RayTracer tracer(s);
    // Needs a medium for the volumetric tracer to matter; a medium of extinction 0 leaves the
    // surface furnace.
    s.media.push_back(Medium::homogeneousBox("none", Bounds3{{0, 0, 0}, {1, 1, 1}}, 0.0f));
    const VolPathTracer pt(s, tracer, 0);
    expectPerBand(estimateLi(pt, randomRayInBox, n), Leq, 0.01, "surface furnace");
  }
  {
    Scene s = furnaceBox(Le, rho);
    RayTracer tracer(s);
    auto m = Medium::homogeneousBox("white", Bounds3{{-0.01f, -0.01f, -0.01f}, {1.01f, 1.01f, 1.01f}}, 2.0f);
    m->setAlbedo(Spectrum(1.0f));
    m->setSpectralExponent(1.0f, 550.0f);  // chromatic extinction, spectral tracking
    m->setHenyeyGreensteinG(0.4f);
    s.media.push_back(m);
    const VolPathTracer pt(s, tracer, 0);
    expectPerBand(estimateLi(pt, randomRayInBox, n), Leq, 0.01, "albedo-1 medium");
  }
  {
    Scene s = furnaceBox(Le, rho);
    RayTracer tracer(s);
    auto m = Medium::homogeneousBox("grey", Bounds3{{-0.01f, -0.01f, -0.01f}, {1.01f, 1.01f, 1.01f}}, 1.5f);
    m->setAlbedo(Spectrum(0.5f));
    m->setEmission(Leq);  // source sigma_a L with L the equilibrium radiance
    s.media.push_back(m);
    const VolPathTracer pt(s, tracer, 0);
    expectPerBand(estimateLi(pt, randomRayInBox, n), Leq, 0.01, "albedo-0.5 emitting medium");
  }
}

TEST(MediaValidation, SingleScatteringFromAPointLightMatchesQuadrature) {
  Scene s;
  const uint32_t black = addMaterial(s, 0.0f, "black");
  s.addQuad({100, -100, 100}, {101, -100, 100}, {101, -99, 100}, {100, -99, 100}, black);  // far away, never hit
  const Vec3 light_p{0.1f, 0.3f, 1.0f};
  addPointLight(s, light_p, 50.0);
  const float sigma = 0.2f, g = 0.3f;
  auto m = Medium::homogeneousBox("thin", Bounds3{{-1, -1, 0}, {1, 1, 2}}, sigma);
  m->setAlbedo(Spectrum(1.0f));
  m->setHenyeyGreensteinG(g);
  s.media.push_back(m);
  RayTracer tracer(s);
  const VolPathTracer pt(s, tracer, 0, /*max_volume_scatterings=*/1);
  const Ray ray{{0, 0, -0.5f}, {0, 0, 1}};
  // Quadrature: L = int_0^2 exp(-sigma t) sigma p(cos) I / d^2 exp(-sigma d_in) dt, d_in the path
  // length of the light's ray inside the box (the light is inside: d_in = d).
  const Spectrum I = s.lights[0].spectrum * float(s.lights[0].intensity_cd);
  double q = 0;
  const int steps = 200000;
  for (int k = 0; k < steps; ++k) {
    const double t = (k + 0.5) * 2.0 / steps;
    const Vec3d x(0, 0, t), lp(light_p.x, light_p.y, light_p.z);
    const Vec3d w = lp - x;
    const double d = length(w), c = w.z / d;
    const double p = (1 - g * g) / (4 * M_PI * std::pow(1 + g * g - 2 * g * c, 1.5));
    q += std::exp(-sigma * t) * sigma * p / (d * d) * std::exp(-sigma * d) * (2.0 / steps);
  }
  const Estimate e = estimateLi(pt, [&](Sampler&) { return ray; }, 400000);
  expectPerBand(e, I * float(q), 0.01, "single scattering");
}

TEST(MediaValidation, DeterministicAcrossThreadCountsAndFiniteAtExtremes) {
  for (float sigma : {1e-6f, 0.7f, 1e4f}) {
    Scene s = smallCornellLikeBox(24, 16);
    auto g = makeGrid(8, 8, 8, 0.125, {0, 0, 0}, [&](const openvdb::Vec3d& p) { return float(sigma * p.y()); });
    auto m = Medium::heterogeneous("smoke", DensityQuantity::Extinction);
    m->addKeyframe(MediumKeyframe{0, g, "mem"});
    m->setAlbedo(Spectrum(0.6f));
    m->setSpectralExponent(1.0f);
    s.media.push_back(m);
    RayTracer tracer(s);
    RenderSettings rs;
    rs.spp = 4;
    rs.seed = 3;
    RenderStats st1, st2;
    rs.threads = 1;
    const Image a = renderPathTraced(s, tracer, s.camera, rs, &st1);
    rs.threads = 2;
    const Image b = renderPathTraced(s, tracer, s.camera, rs, &st2);
    EXPECT_EQ(st1.nonfinite_rejected, 0u) << sigma;
    EXPECT_EQ(st2.nonfinite_rejected, 0u) << sigma;
    for (size_t i = 0; i < a.pixels.size(); ++i) {
      ASSERT_TRUE(a.pixels[i].isFinite());
      ASSERT_TRUE(a.pixels[i] == b.pixels[i]) << "pixel " << i << " differs between 1 and 2 threads, sigma " << sigma;
    }
  }
}
