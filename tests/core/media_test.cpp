#include "core/media.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <openvdb/io/Stream.h>
#include <openvdb/tools/Interpolation.h>

#include "core/error.h"
#include "core/majorant_grid.h"
#include "tests/core/media_test_util.h"

using namespace smokevis;
using smokevis::testing::makeGrid;

namespace {
std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
MediumKeyframe kf(openvdb::FloatGrid::Ptr g, float t) {
  MediumKeyframe k;
  k.grid = g;
  k.time = t;
  k.source = "mem";
  return k;
}
}  // namespace

TEST(Medium, HomogeneousBoxCoefficients) {
  auto m = Medium::homogeneousBox("fog", Bounds3{{0, 0, 0}, {1, 2, 3}}, 0.5f);
  m->setAlbedo(Spectrum(0.8f));
  EXPECT_FLOAT_EQ(m->referenceExtinction({0.5f, 1, 1}, 0), 0.5f);
  EXPECT_FLOAT_EQ(m->referenceExtinction({1.5f, 1, 1}, 0), 0.0f);
  const MediumProperties p = m->properties({0.5f, 1, 1}, 0);
  EXPECT_NEAR(p.sigma_s[10], 0.4f, 1e-6);
  EXPECT_NEAR(p.sigma_a[10], 0.1f, 1e-6);
}

TEST(Medium, SpectralShapePowerLaw) {
  auto m = Medium::homogeneousBox("soot", Bounds3{{0, 0, 0}, {1, 1, 1}}, 1.0f);
  m->setSpectralExponent(1.0f, 633.0f);
  for (int b = 0; b < kSpectrumBands; ++b) EXPECT_NEAR(m->extinctionShape()[b], 633.0f / bandCenter(b), 1e-5);
  EXPECT_NEAR(m->shapeMax(), 633.0f / 380.0f, 1e-5);
}

TEST(Medium, GridSamplesAtVoxelCentresAndHonoursTransform) {
  // sigma = 1 + 2x + 3y + 4z is linear: trilinear interpolation reproduces it exactly inside.
  auto g = makeGrid(10, 10, 10, 0.2, {5, -1, 2}, [](const openvdb::Vec3d& p) {
    return float(1 + 2 * (p.x() - 5) + 3 * (p.y() + 1) + 4 * (p.z() - 2));
  });
  auto m = Medium::heterogeneous("smoke", DensityQuantity::Extinction);
  m->addKeyframe(kf(g, 0));
  // voxel (0,0,0) centre is (5.1, -0.9, 2.1)
  EXPECT_NEAR(m->referenceExtinction({5.1f, -0.9f, 2.1f}, 0), 1 + 0.2f + 0.3f + 0.4f, 1e-4);
  EXPECT_NEAR(m->referenceExtinction({5.77f, -0.33f, 3.01f}, 0), 1 + 2 * 0.77f + 3 * 0.67f + 4 * 1.01f, 1e-3);
  EXPECT_FLOAT_EQ(m->referenceExtinction({0, 0, 0}, 0), 0.0f);  // outside the region
  // Bounds: active voxel centres 5.1..6.9, grown by one voxel.
  EXPECT_NEAR(m->bounds().lo.x, 4.9f, 1e-4);
  EXPECT_NEAR(m->bounds().hi.x, 7.1f, 1e-4);
}

TEST(Medium, SootDensityUsesMassExtinction) {
  auto g = makeGrid(4, 4, 4, 0.25, {0, 0, 0}, [](const openvdb::Vec3d&) { return 1e-4f; }, "soot_density");
  auto m = Medium::heterogeneous("soot", DensityQuantity::SootDensity);
  m->addKeyframe(kf(g, 0));
  EXPECT_NEAR(m->referenceExtinction({0.5f, 0.5f, 0.5f}, 0), 0.87f, 1e-5);
  m->setMassExtinction(10000);
  EXPECT_NEAR(m->referenceExtinction({0.5f, 0.5f, 0.5f}, 0), 1.0f, 1e-5);
}

TEST(Medium, KeyframesBlendLinearlyAndClamp) {
  auto a = makeGrid(4, 4, 4, 0.25, {0, 0, 0}, [](const openvdb::Vec3d&) { return 1.0f; });
  auto b = makeGrid(4, 4, 4, 0.25, {0, 0, 0}, [](const openvdb::Vec3d&) { return 3.0f; });
  auto c = makeGrid(4, 4, 4, 0.25, {0, 0, 0}, [](const openvdb::Vec3d&) { return 0.5f; });
  auto m = Medium::heterogeneous("smoke", DensityQuantity::Extinction);
  m->addKeyframe(kf(b, 10));
  m->addKeyframe(kf(a, 0));  // out of order on purpose
  const Vec3 p{0.5f, 0.5f, 0.5f};
  EXPECT_FLOAT_EQ(m->referenceExtinction(p, -5), 1.0f);
  EXPECT_FLOAT_EQ(m->referenceExtinction(p, 0), 1.0f);
  EXPECT_NEAR(m->referenceExtinction(p, 2.5f), 1.5f, 1e-6);
  EXPECT_FLOAT_EQ(m->referenceExtinction(p, 10), 3.0f);
  EXPECT_FLOAT_EQ(m->referenceExtinction(p, 99), 3.0f);
  m->addKeyframe(kf(c, 20));  // added at run time (the daemon's path)
  EXPECT_NEAR(m->referenceExtinction(p, 15), 1.75f, 1e-6);
  EXPECT_FLOAT_EQ(m->referenceExtinction(p, 30), 0.5f);
  EXPECT_GE(m->majorantGrid()->maxValue(1, 2, 0.5f), 1.75f);
}

TEST(Medium, RejectsBadGridsNamingFileAndGrid) {
  const std::string dir = smokevis::testing::tempDir("media_bad");
  const std::string missing = dir + "/nope.vdb";
  std::string e = errorOf([&] { Medium::readKeyframe(missing, "extinction", 0); });
  EXPECT_NE(e.find("nope.vdb"), std::string::npos) << e;
  EXPECT_NE(e.find("not found"), std::string::npos) << e;

  auto good = makeGrid(2, 2, 2, 0.5, {0, 0, 0}, [](const openvdb::Vec3d&) { return 1.0f; }, "extinction");
  auto nan = makeGrid(2, 2, 2, 0.5, {0, 0, 0}, [](const openvdb::Vec3d& p) { return p.x() > 0.5 ? NAN : 1.0f; }, "nan");
  auto neg = makeGrid(2, 2, 2, 0.5, {0, 0, 0}, [](const openvdb::Vec3d&) { return -1.0f; }, "negative");
  auto empty = openvdb::FloatGrid::create(0.0f);
  empty->setName("empty");
  auto vec = openvdb::Vec3SGrid::create();
  vec->setName("velocity");
  vec->tree().setValue(openvdb::Coord(0, 0, 0), openvdb::Vec3f(1, 0, 0));
  const std::string f = dir + "/grids.vdb";
  smokevis::testing::writeGrids(f, {good, nan, neg, empty, vec});

  EXPECT_NO_THROW(Medium::readKeyframe(f, "extinction", 0));
  e = errorOf([&] { Medium::readKeyframe(f, "soot_density", 0); });
  EXPECT_NE(e.find("grids.vdb"), std::string::npos) << e;
  EXPECT_NE(e.find("'soot_density'"), std::string::npos) << e;
  EXPECT_NE(e.find("extinction"), std::string::npos) << e;  // lists what the file has
  e = errorOf([&] { Medium::readKeyframe(f, "nan", 0); });
  EXPECT_NE(e.find("non-finite"), std::string::npos) << e;
  EXPECT_NE(e.find("'nan'"), std::string::npos) << e;
  e = errorOf([&] { Medium::readKeyframe(f, "negative", 0); });
  EXPECT_NE(e.find("negative"), std::string::npos) << e;
  e = errorOf([&] { Medium::readKeyframe(f, "empty", 0); });
  EXPECT_NE(e.find("empty"), std::string::npos) << e;
  e = errorOf([&] { Medium::readKeyframe(f, "velocity", 0); });
  EXPECT_NE(e.find("expected float"), std::string::npos) << e;
  EXPECT_NE(e.find("grids.vdb"), std::string::npos) << e;

  // A file cut short (an interrupted copy): OpenVDB alone reads it without an error and leaves the
  // missing voxel values as they come. Refused at any cut, naming the file and the sizes.
  auto big = makeGrid(16, 16, 16, 0.25, {0, 0, 0}, [](const openvdb::Vec3d& p) { return float(1 + p.x()); }, "extinction");
  const std::string whole = dir + "/whole.vdb";
  smokevis::testing::writeGrids(whole, {big});
  EXPECT_NO_THROW(Medium::readKeyframe(whole, "extinction", 0));
  const auto size = std::filesystem::file_size(whole);
  for (const double keep : {0.98, 0.6, 0.2}) {
    const std::string cut = dir + "/cut.vdb";
    std::filesystem::copy_file(whole, cut, std::filesystem::copy_options::overwrite_existing);
    std::filesystem::resize_file(cut, uintmax_t(keep * double(size)));
    e = errorOf([&] { Medium::readKeyframe(cut, "extinction", 0); });
    EXPECT_NE(e.find("cut.vdb"), std::string::npos) << keep << ": " << e;
    EXPECT_NE(e.find("truncated"), std::string::npos) << keep << ": " << e;
  }
}

// A flipped byte in a count or length of a VDB's header made OpenVDB's reader allocate gigabytes
// (a 2 GB grid name; 4e9 metadata entries read past the end of the file for half a minute; found
// by fuzzing). Each is refused at once, naming the file and what is wrong.
TEST(Medium, CorruptCountsInAVdbHeaderAreRefusedBeforeTheyAreAllocated) {
  const std::string dir = smokevis::testing::tempDir("media_counts");
  auto g = makeGrid(4, 4, 4, 0.25, {0, 0, 0}, [](const openvdb::Vec3d&) { return 1.0f; }, "extinction");
  const std::string whole = dir + "/whole.vdb";
  smokevis::testing::writeGrids(whole, {g});
  ASSERT_NO_THROW(Medium::readKeyframe(whole, "extinction", 0));
  std::string bytes;
  {
    std::ifstream in(whole, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  const auto u32 = [](uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
  // The grid name's length in its descriptor (name, type, instance parent, then the grid's byte
  // offset), and the first entry of the grid's own metadata (after its compression flags and the
  // entry count).
  const size_t name_at = bytes.find(u32(10) + "extinction" + u32(16) + "Tree_float_5_4_3" + u32(0));
  ASSERT_NE(name_at, std::string::npos);
  int64_t grid_pos = 0;
  std::memcpy(&grid_pos, bytes.data() + name_at + 4 + 10 + 4 + 16 + 4, 8);
  ASSERT_GT(grid_pos, 0);
  ASSERT_LT(uint64_t(grid_pos) + 12, bytes.size());
  const size_t grid_meta_at = size_t(grid_pos) + 8;
  const size_t file_meta_count_at = name_at - 8;  // then the grid count, then the descriptor
  ASSERT_EQ(bytes.substr(file_meta_count_at, 8), u32(0) + u32(1)) << "no file metadata, one grid";
  struct Flip {
    size_t at;
    uint32_t value;
    const char* names;
  };
  for (const Flip& c : {Flip{name_at, 0x7fffffffu, "a grid name"}, Flip{file_meta_count_at, 0xffffff00u, "metadata count"},
                        Flip{grid_meta_at - 4, 0x40000000u, "grid 'extinction' metadata count"},
                        Flip{grid_meta_at, 0x7ffffff0u, "grid 'extinction' metadata name"}}) {
    std::string b = bytes;
    b.replace(c.at, 4, u32(c.value));
    const std::string bad = dir + "/bad.vdb";
    std::ofstream(bad, std::ios::binary) << b;
    const std::string e = errorOf([&] { Medium::readKeyframe(bad, "extinction", 0); });
    EXPECT_NE(e.find("bad.vdb"), std::string::npos) << c.names << ": " << e;
    EXPECT_NE(e.find("corrupt VDB file"), std::string::npos) << c.names << ": " << e;
    EXPECT_NE(e.find(c.names), std::string::npos) << e;
    EXPECT_NE(e.find("left in the file"), std::string::npos) << c.names << ": " << e;
  }
  // A file written as a stream has no grid offsets, but io::File::open still reads its metadata.
  const std::string streamed = dir + "/streamed.vdb";
  {
    std::ofstream os(streamed, std::ios::binary);
    openvdb::io::Stream(os).write(openvdb::GridCPtrVec{g});
  }
  std::string sb;
  {
    std::ifstream in(streamed, std::ios::binary);
    sb.assign(std::istreambuf_iterator<char>(in), {});
  }
  ASSERT_EQ(sb[20], 0) << "no grid offsets";
  ASSERT_EQ(sb.substr(file_meta_count_at, 4), u32(0));
  sb.replace(file_meta_count_at, 4, u32(0xffffff00u));
  std::ofstream(dir + "/streamed_bad.vdb", std::ios::binary) << sb;
  const std::string e = errorOf([&] { Medium::readKeyframe(dir + "/streamed_bad.vdb", "extinction", 0); });
  EXPECT_NE(e.find("the file's metadata count at byte 57"), std::string::npos) << e;
}

TEST(Medium, MeshRegionMatchesBox) {
  // Unit cube as 12 triangles.
  const Vec3 v[8] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  const int f[6][4] = {{0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 5, 4}, {3, 2, 6, 7}, {0, 3, 7, 4}, {1, 2, 6, 5}};
  std::vector<Vec3> tris;
  for (auto& q : f) {
    for (int k : {0, 1, 2}) tris.push_back(v[q[k]]);
    for (int k : {0, 2, 3}) tris.push_back(v[q[k]]);
  }
  auto m = Medium::homogeneousMesh("cube", tris, 2.0f);
  EXPECT_TRUE(m->inside({0.3f, 0.6f, 0.2f}));
  EXPECT_FALSE(m->inside({1.3f, 0.6f, 0.2f}));
  float t0[Medium::kMaxIntervals], t1[Medium::kMaxIntervals];
  const Ray r{{-1, 0.4f, 0.3f}, {1, 0, 0}};
  ASSERT_EQ(m->regionIntervals(r, 100, t0, t1), 1);
  EXPECT_NEAR(t0[0], 1.0f, 1e-5);
  EXPECT_NEAR(t1[0], 2.0f, 1e-5);
  const Ray inside{{0.5f, 0.4f, 0.3f}, {0, 0, 1}};
  ASSERT_EQ(m->regionIntervals(inside, 100, t0, t1), 1);
  EXPECT_NEAR(t0[0], 0.0f, 1e-6);
  EXPECT_NEAR(t1[0], 0.7f, 1e-5);
  TrackingRng rng(1);
  EXPECT_NEAR(transmittance({m}, {-1, 0.4f, 0.3f}, {3, 0.4f, 0.3f}, 0, rng)[5], std::exp(-2.0f), 1e-5);
}

TEST(Medium, HenyeyGreensteinIsNormalisedAndSampledByItsPdf) {
  for (float g : {0.0f, 0.5f, -0.7f}) {
    double integral = 0;
    const int n = 20000;
    for (int i = 0; i < n; ++i) integral += 2 * kPi * henyeyGreenstein(-1 + 2 * (i + 0.5f) / n, g) * 2.0 / n;
    EXPECT_NEAR(integral, 1.0, 2e-3) << g;
    TrackingRng rng(7);
    double mean_cos = 0;
    const Vec3 d = normalize(Vec3(1, 2, 3));
    for (int i = 0; i < 20000; ++i) {
      float pdf;
      const Vec3 w = sampleHenyeyGreenstein(d, g, rng.uniform(), rng.uniform(), &pdf);
      EXPECT_NEAR(pdf, henyeyGreenstein(dot(d, w), g), 1e-3f * pdf + 1e-6f);
      mean_cos += dot(d, w) / 20000.0;
    }
    EXPECT_NEAR(mean_cos, g, 0.02) << g;  // <cos> = g
  }
}

TEST(Medium, RatioTrackingTransmittanceIsUnbiasedInAGrid) {
  auto g = makeGrid(20, 4, 4, 0.1, {0, 0, 0}, [](const openvdb::Vec3d& p) { return float(5 * p.x()); });
  auto m = Medium::heterogeneous("ramp", DensityQuantity::Extinction);
  m->addKeyframe(kf(g, 0));
  m->setSpectralExponent(1.3f, 550.0f);
  const Vec3 a{0.05f, 0.2f, 0.2f}, b{1.95f, 0.2f, 0.2f};
  // Along x the field is 5x exactly (linear) between the first and last voxel centres.
  const double tau_ref = 2.5 * (1.95 * 1.95 - 0.05 * 0.05);
  const Spectrum tau = opticalDepth({m}, a, b, 0);
  EXPECT_NEAR(tau[17], tau_ref * m->extinctionShape()[17], 1e-3 * tau_ref);
  TrackingRng rng(3);
  Spectrum mean(0.0f);
  const int n = 40000;
  for (int i = 0; i < n; ++i) mean += transmittance({m}, a, b, 0, rng) / float(n);
  for (int band : {0, 17, 40}) {
    const double T = std::exp(-tau_ref * m->extinctionShape()[band]);
    EXPECT_NEAR(mean[band], T, 0.02 * T + 1e-3) << band;
  }
}

TEST(Medium, FreeFlightEscapesWithTransmittanceProbability) {
  // Absorbing only, grey: the free-flight estimator of transmittance, E[beta * 1{escaped}], equals
  // exp(-sigma d). (A medium that neither scatters nor emits is not tracked: every path escapes
  // with beta = exp(-sigma d); a tracked one escapes with that probability and beta = 1.)
  auto m = Medium::homogeneousBox("abs", Bounds3{{0, 0, 0}, {1, 1, 1}}, 1.5f);
  TrackingRng rng(11);
  double estimate = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    Spectrum beta(1.0f), L(0.0f);
    const MediumEvent e = sampleFreeFlight({m}, Ray{{-1, 0.5f, 0.5f}, {1, 0, 0}}, 10.0f, 0, rng, beta, L);
    ASSERT_NE(e.kind, MediumEvent::Scattered) << "an absorbing-only medium never scatters";
    if (e.kind == MediumEvent::Escaped) {
      EXPECT_FLOAT_EQ(beta[3], beta[30]) << "grey medium: the same weight in every band";
      estimate += beta[3];
    }
  }
  EXPECT_NEAR(estimate / n, std::exp(-1.5), 0.005);
}

TEST(Medium, EmptyAndExtremeDensitiesStayFinite) {
  for (float sigma : {1e-6f, 1e4f}) {
    auto m = Medium::homogeneousBox("x", Bounds3{{0, 0, 0}, {1, 1, 1}}, sigma);
    m->setAlbedo(Spectrum(0.5f));
    TrackingRng rng(5);
    for (int i = 0; i < 1000; ++i) {
      Spectrum beta(1.0f), L(0.0f);
      sampleFreeFlight({m}, Ray{{0.5f, 0.5f, 0.5f}, normalize(Vec3(1, 1, 0.3f))}, 10.0f, 0, rng, beta, L);
      EXPECT_TRUE(beta.isFinite());
      EXPECT_TRUE(transmittance({m}, {0.1f, 0.1f, 0.1f}, {0.9f, 0.8f, 0.7f}, 0, rng).isFinite());
    }
  }
}

// opticalDepth's step in voxels (the volume cache's placement probe marches in 2-voxel steps): on a
// linear field any step is exact; on a smooth one 2-voxel steps stay within 1 % of the default
// half-voxel march.
TEST(Medium, CoarserOpticalDepthStepsStayCloseOnSmoothFields) {
  auto ramp = makeGrid(20, 4, 4, 0.1, {0, 0, 0}, [](const openvdb::Vec3d& p) { return float(5 * p.x()); });
  auto m = Medium::heterogeneous("ramp", DensityQuantity::Extinction);
  m->addKeyframe(kf(ramp, 0));
  const Vec3 a{0.05f, 0.2f, 0.2f}, b{1.95f, 0.2f, 0.2f};
  const double tau_ref = 2.5 * (1.95 * 1.95 - 0.05 * 0.05);
  for (float step : {0.5f, 2.0f, 4.0f}) EXPECT_NEAR(opticalDepth({m}, a, b, 0, step)[0], tau_ref, 1e-3 * tau_ref) << step;
  auto f = [](const openvdb::Vec3d& p) { return float(1.0 + 0.5 * std::sin(3 * p.x()) * std::cos(2 * p.y()) + 0.5 * p.z()); };
  auto smooth = Medium::heterogeneous("smooth", DensityQuantity::Extinction);
  smooth->addKeyframe(kf(makeGrid(40, 20, 20, 0.1, {0, 0, 0}, f), 0));
  TrackingRng rng(5);
  for (int i = 0; i < 200; ++i) {
    const Vec3 p0{3.9f * rng.uniform(), 1.9f * rng.uniform(), 1.9f * rng.uniform()};
    const Vec3 p1{3.9f * rng.uniform(), 1.9f * rng.uniform(), 1.9f * rng.uniform()};
    const float fine = opticalDepth({smooth}, p0, p1, 0)[0];
    EXPECT_NEAR(opticalDepth({smooth}, p0, p1, 0, 2.0f)[0], fine, 0.01f * fine + 1e-5f) << i;
  }
}

// DensityLookup reads keyframes from dense copies of their voxels (core/media.cpp): the tree's own
// trilinear samples, exactly, also near and beyond the grid's border and across a non-zero tile;
// opticalDepth's index-space march gives the midpoint sum of those samples to float rounding.
TEST(Medium, DenseKeyframeCopiesSampleAsTheTree) {
  auto f = [](const openvdb::Vec3d& p) { return float(1.0 + std::sin(3 * p.x()) * std::cos(2 * p.y()) + 0.5 * p.z()); };
  auto g = [](const openvdb::Vec3d& p) { return float(0.2 + p.x() * p.y()); };
  auto a = makeGrid(13, 7, 9, 0.125, {0.3, -0.2, 0.1}, f);
  auto b = makeGrid(9, 11, 5, 0.1, {0.2, 0.0, 0.15}, g);
  b->tree().addTile(1, openvdb::Coord(64, 0, 0), 2.0f, true);  // an 8^3 tile beyond the voxels
  auto m = Medium::heterogeneous("smoke", DensityQuantity::Extinction);
  m->addKeyframe(kf(a, 0));
  m->addKeyframe(kf(b, 10));
  TrackingRng rng(7);
  for (const float t : {0.0f, 3.5f, 10.0f}) {
    const float w = t / 10.0f;
    for (int i = 0; i < 2000; ++i) {
      const Vec3 p{-0.2f + 8.0f * rng.uniform(), -0.5f + 2.0f * rng.uniform(), -0.2f + 1.8f * rng.uniform()};
      const openvdb::Vec3d wp(p.x, p.y, p.z);
      float ref = 0;
      if (w < 1) ref += (1 - w) * openvdb::tools::BoxSampler::sample(a->tree(), a->transform().worldToIndex(wp));
      if (w > 0) ref += w * openvdb::tools::BoxSampler::sample(b->tree(), b->transform().worldToIndex(wp));
      if (!m->bounds().contains(p)) ref = 0;
      ASSERT_EQ(m->referenceExtinction(p, t), std::max(0.0f, ref)) << t << " " << p.x << " " << p.y << " " << p.z;
    }
    for (int i = 0; i < 200; ++i) {
      const Vec3 p0{-0.2f + 8.0f * rng.uniform(), -0.5f + 2.0f * rng.uniform(), -0.2f + 1.8f * rng.uniform()};
      const Vec3 p1{-0.2f + 8.0f * rng.uniform(), -0.5f + 2.0f * rng.uniform(), -0.2f + 1.8f * rng.uniform()};
      const float len = distance(p0, p1);
      const Ray ray{p0, (p1 - p0) / len};
      float t0[Medium::kMaxIntervals], t1[Medium::kMaxIntervals];
      const int n = m->regionIntervals(ray, len, t0, t1);
      double sum = 0;
      for (int k = 0; k < n; ++k) {
        const int steps = std::max(1, int(std::ceil((t1[k] - t0[k]) / (0.5f * m->voxelSize()))));
        const float dt = (t1[k] - t0[k]) / float(steps);
        double s = 0;
        for (int j = 0; j < steps; ++j) s += m->referenceExtinction(ray.at(t0[k] + (float(j) + 0.5f) * dt), t);
        sum += s * dt;
      }
      EXPECT_NEAR(opticalDepth({m}, p0, p1, t)[0], sum, 1e-5 * sum + 1e-6) << t << " " << i;
    }
  }
}

TEST(Medium, TwoVoxelsFarApartKeepTheTreeWalkAndSampleRight) {
  // Voxels 2^31 index steps apart: the dense copy's extent overflows 32 bits; the medium must fall
  // back to the tree, not write past a buffer sized by the wrapped count.
  openvdb::initialize();
  auto g = openvdb::FloatGrid::create(0.0f);
  g->setTransform(openvdb::math::Transform::createLinearTransform(1e-3));
  g->setName("extinction");
  g->tree().setValue(openvdb::Coord(-1073741000, 0, 0), 2.0f);
  g->tree().setValue(openvdb::Coord(1073741000, 0, 0), 3.0f);
  auto m = Medium::heterogeneous("smoke", DensityQuantity::Extinction);
  m->addKeyframe(kf(g, 0));
  EXPECT_GT(m->bounds().hi.x, 1.07e6f);
  EXPECT_LT(m->bounds().lo.x, -1.07e6f);
  EXPECT_EQ(m->referenceExtinction({0.0f, 0.0f, 0.0f}, 0), 0.0f);  // between the two: no smoke
}

TEST(Medium, ExtinctionBeyondTheLimitIsRefusedNamingTheGrid) {
  auto ok = makeGrid(2, 2, 2, 0.5, {0, 0, 0}, [](const openvdb::Vec3d&) { return float(Medium::kMaxExtinction); });
  auto too_dense = makeGrid(2, 2, 2, 0.5, {0, 0, 0}, [](const openvdb::Vec3d&) { return 1.5e28f; });
  auto m = Medium::heterogeneous("smoke", DensityQuantity::Extinction);
  EXPECT_NO_THROW(m->addKeyframe(kf(ok, 0)));
  try {
    m->addKeyframe(kf(too_dense, 10));
    ADD_FAILURE() << "1.5e28 1/m accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("at most 10000 1/m"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("grid 'extinction'"), std::string::npos) << e.what();
  }
  EXPECT_EQ(m->keyframes().size(), 1u);
  // Soot density counts with its mass extinction: 2 kg/m^3 x 8700 m^2/kg is 17 400 1/m.
  auto soot = Medium::heterogeneous("soot", DensityQuantity::SootDensity);
  soot->setMassExtinction(8700);
  EXPECT_THROW(soot->addKeyframe(kf(makeGrid(2, 2, 2, 0.5, {0, 0, 0}, [](const openvdb::Vec3d&) { return 2.0f; }), 0)),
               InputError);
}

TEST(Medium, RemoveKeyframeUndoesAnAdd) {
  auto a = makeGrid(3, 3, 3, 0.5, {0, 0, 0}, [](const openvdb::Vec3d&) { return 1.0f; });
  auto b = makeGrid(3, 3, 3, 0.5, {0, 0, 0}, [](const openvdb::Vec3d&) { return 5.0f; });
  auto m = Medium::heterogeneous("smoke", DensityQuantity::Extinction);
  m->addKeyframe(kf(a, 0));
  const float before = m->referenceExtinction({0.7f, 0.7f, 0.7f}, 20);
  m->addKeyframe(kf(b, 10));
  EXPECT_FLOAT_EQ(m->referenceExtinction({0.7f, 0.7f, 0.7f}, 20), 5.0f);
  EXPECT_TRUE(m->removeKeyframe(10));
  EXPECT_FALSE(m->removeKeyframe(10));
  EXPECT_EQ(m->keyframes().size(), 1u);
  EXPECT_FLOAT_EQ(m->referenceExtinction({0.7f, 0.7f, 0.7f}, 20), before);
}
