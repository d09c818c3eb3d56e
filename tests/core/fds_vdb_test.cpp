// FDS → OpenVDB keyframes: the voxels carry the FDS node values, the grid transform places them,
// trilinear VDB sampling reproduces the FDS field.
#include "core/fds_vdb.h"

#include <gtest/gtest.h>

#include <openvdb/io/File.h>
#include <openvdb/tools/Interpolation.h>

#include <functional>
#include <random>

#include "core/error.h"
#include "tests/core/fds_test_case.h"

using namespace smokevis;
using namespace smokevis::fds;
using namespace smokevis::fds_test;

namespace {
const std::string kSmv = SMOKEVIS_DATA_DIR "/fds/corridor/corridor.smv";

float sampleWorld(const openvdb::FloatGrid& g, const Vec3d& w) {
  const openvdb::Vec3d ijk = g.transform().worldToIndex(openvdb::Vec3d(w.x, w.y, w.z));
  return openvdb::tools::BoxSampler::sample(g.tree(), ijk);
}
}  // namespace

TEST(FdsVdb, CorridorNodesBecomeVoxels) {
  const FdsCase fc(kSmv);
  const ExtinctionField f = fc.extinction(Source::Plot3d, 4);  // 60.01 s
  const auto grid = extinctionToVdb(f, Placement{}, {}, kSmv);
  EXPECT_EQ(grid->getName(), "extinction");
  EXPECT_DOUBLE_EQ(grid->metaValue<double>("time"), 60.01);
  EXPECT_EQ(grid->background(), 0.0f);
  EXPECT_NEAR(grid->voxelSize()[0], 0.2, 1e-12);
  const MeshField& m = f.meshes[0];
  size_t positive = 0;
  auto acc = grid->getConstAccessor();
  for (int k = 0; k < m.nz(); ++k)
    for (int j = 0; j < m.ny(); ++j)
      for (int i = 0; i < m.nx(); ++i) {
        const float v = m.at(i, j, k);
        positive += v > 0;
        ASSERT_FLOAT_EQ(acc.getValue(openvdb::Coord(i, j, k)), v) << i << "," << j << "," << k;
        const auto w = grid->indexToWorld(openvdb::Coord(i, j, k));
        ASSERT_NEAR(w.x(), m.x()[size_t(i)], 1e-9);
        ASSERT_NEAR(w.z(), m.z()[size_t(k)], 1e-9);
      }
  EXPECT_EQ(size_t(grid->activeVoxelCount()), positive);
  // BoxSampler at the devices == the FDS trilinear field.
  for (const Vec3d p : {Vec3d(2.1, 1.1, 1.9), Vec3d(6.1, 1.1, 1.9), Vec3d(9.5, 1.1, 1.9), Vec3d(0.03, 1.97, 2.39)})
    EXPECT_NEAR(sampleWorld(*grid, p), f.extinctionAt(p), 1e-5 * f.extinctionAt(p));
}

TEST(FdsVdb, PlacementTransformsTheGrid) {
  const FdsCase fc(kSmv);
  const ExtinctionField f = fc.extinction(Source::Plot3d, 2);
  const Placement pl = Placement::parse("z_up_to_y_up; rotate_y:30; translate:100000,2,-50");
  const auto grid = extinctionToVdb(f, pl);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int n = 0; n < 300; ++n) {
    const Vec3d p(10 * u(rng), 2 * u(rng), 2.4 * u(rng));
    EXPECT_NEAR(sampleWorld(*grid, pl.apply(p)), f.extinctionAt(p), 2e-3 + 2e-3 * f.extinctionAt(p));
  }
  // z_up_to_y_up maps FDS z (up) to scene y.
  const Vec3d up = Placement::parse("z_up_to_y_up").apply(Vec3d(1, 2, 3));
  EXPECT_EQ(up.x, 1.0);
  EXPECT_EQ(up.y, 3.0);
  EXPECT_EQ(up.z, -2.0);
  auto err = [](const std::string& s) {
    try {
      Placement::parse(s);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(err("matrix:2,0,0,0, 0,1,0,0, 0,0,1,0").find("rigid"), std::string::npos);
  EXPECT_NE(err("matrix:-1,0,0,0, 0,1,0,0, 0,0,1,0").find("reflection"), std::string::npos);
  EXPECT_NE(err("scale:2").find("unknown placement step"), std::string::npos);
  EXPECT_NE(err("translate:1,2").find("3 numbers"), std::string::npos);
}

// Two meshes of different resolution: one lattice at the finer spacing, sampled from the FDS
// field; the linear field is reproduced everywhere, across the seam.
TEST(FdsVdb, TwoMeshCaseWrittenAndReadBack) {
  const fs::path dir = tempDir("vdb");
  const FdsCase fc(writeTwoMeshCase(dir / "case"));
  const auto written = writeVdbKeyframes(fc, Source::Plot3d, Placement::parse("translate:0,0,1"), (dir / "out").string());
  ASSERT_EQ(written.size(), 1u);
  EXPECT_DOUBLE_EQ(written[0].time, 5.0);
  EXPECT_EQ(written[0].active_voxels, size_t(21 * 9 * 7));  // 2 m / 0.1 m + 1 nodes, ...
  std::ifstream jf(dir / "out" / "keyframes.json");
  const auto j = nlohmann::json::parse(jf);
  EXPECT_EQ(j["format"], "smokevis-keyframes/1");
  EXPECT_EQ(j["grid"], "extinction");
  EXPECT_EQ(j["keyframes"][0]["time"], 5.0);
  EXPECT_EQ(j["keyframes"][0]["vdb"], written[0].file);
  EXPECT_EQ(j["keyframes"][0]["grid"], "extinction");
  EXPECT_EQ(j["transform"][11], 1.0);
  // Provenance relative to the output folder (no absolute path of this machine in the files), and
  // it resolves to the case from there.
  EXPECT_EQ(j["fds_case"], "../case/two.smv");
  EXPECT_TRUE(fs::equivalent(dir / "out" / j["fds_case"].get<std::string>(), dir / "case" / "two.smv"));
  openvdb::io::File file((dir / "out" / written[0].file).string());
  file.open();
  auto base = file.readGrid("extinction");
  file.close();
  auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
  ASSERT_TRUE(grid);
  EXPECT_EQ(grid->metaValue<std::string>("fds_case"), "../case/two.smv");
  EXPECT_NEAR(grid->voxelSize()[0], 0.1, 1e-12);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(0.0, 2.0), uy(0.0, 0.8), uz(0.0, 0.6);
  for (int n = 0; n < 500; ++n) {
    const Vec3d p(ux(rng), uy(rng), uz(rng));
    EXPECT_NEAR(sampleWorld(*grid, Vec3d(p.x, p.y, p.z + 1.0)), linearK(p.x, p.y, p.z), 1e-4);
  }
  // In-memory keyframes, as core/media.h takes them.
  const auto kfs = fdsKeyframes(fc, Source::Smoke3d, Placement{});
  ASSERT_EQ(kfs.size(), 2u);
  EXPECT_FLOAT_EQ(kfs[1].time, 5.0f);
  EXPECT_EQ(kfs[0].grid->activeVoxelCount(), 0);  // frame 0 is clear air
  fs::remove_all(dir);
}

// fds_case is written relative to the output folder whatever form the paths were given in
// (relative to the working directory, with "..", through a symlink), and stays absolute only when
// no relative path exists.
TEST(FdsVdb, CaseRecordedRelativeToTheOutputFolder) {
  const fs::path dir = tempDir("rel");
  fs::create_directories(dir / "data" / "fds");
  fs::create_directories(dir / "scenes" / "s" / "smoke");
  std::ofstream(dir / "data" / "fds" / "c.smv") << "";
  EXPECT_EQ(caseRelativeTo((dir / "data/fds/c.smv").string(), (dir / "scenes/s/smoke").string()),
            "../../../data/fds/c.smv");
  EXPECT_EQ(caseRelativeTo((dir / "scenes/../data/fds/c.smv").string(), (dir / "scenes/s/smoke/").string()),
            "../../../data/fds/c.smv");
  EXPECT_EQ(caseRelativeTo((dir / "data/fds/c.smv").string(), (dir / "data/fds").string()), "c.smv");
  // A not-yet-existing output folder, and one reached through a symlink.
  EXPECT_EQ(caseRelativeTo((dir / "data/fds/c.smv").string(), (dir / "new/out").string()), "../../data/fds/c.smv");
  fs::create_directory_symlink(dir / "scenes" / "s", dir / "link");
  EXPECT_EQ(caseRelativeTo((dir / "data/fds/c.smv").string(), (dir / "link/smoke").string()),
            "../../../data/fds/c.smv");
  // Relative to the working directory.
  const fs::path cwd = fs::current_path();
  fs::current_path(dir);
  EXPECT_EQ(caseRelativeTo("data/fds/c.smv", "scenes/s/smoke"), "../../../data/fds/c.smv");
  fs::current_path(cwd);
  fs::remove_all(dir);
}

TEST(FdsVdb, VoxelSizesAndPlacementsOutsideTheirRangeAreInputErrors) {
  const FdsCase fc(kSmv);
  const ExtinctionField f = fc.extinction(Source::Plot3d, 0);
  auto error = [&](const std::function<void()>& fn) {
    try {
      fn();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  // 1e-300 m made OpenVDB throw ArithmeticError; 2 mm over this 10 m corridor is 3e8 voxels.
  for (const double h : {1e-300, 2e-3, 1e300}) {
    VdbOptions o;
    o.voxel_size = h;
    EXPECT_NE(error([&] { extinctionToVdb(f, Placement{}, o, kSmv); }).find("voxel size"), std::string::npos) << h;
  }
  // A NaN translation was written into the VDB's transform (and as null into keyframes.json).
  EXPECT_NE(error([] { Placement::parse("translate:nan,0,0"); }).find("is not a number"), std::string::npos);
  EXPECT_NE(error([] { Placement::parse("rotate_x:inf"); }).find("is not a number"), std::string::npos);
  EXPECT_NE(error([] { Placement::parse("translate:1e300,0,0"); }).find("within 1e7"), std::string::npos);
}
