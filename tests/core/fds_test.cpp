// FDS import: cross-checks against FDS's own numbers on the bundled corridor case
// (data/fds/corridor, FDS 6.9.1), a hand-made two-mesh case, and error handling.
#include "core/fds.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iomanip>
#include <unistd.h>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "core/error.h"
#include "core/fds_plot3d.h"
#include "core/fds_smoke3d.h"
#include "tests/core/fds_test_case.h"

namespace fs = std::filesystem;
using namespace smokevis;
using namespace smokevis::fds;
using namespace smokevis::fds_test;

namespace {

const std::string kCase = SMOKEVIS_DATA_DIR "/fds/corridor";
const std::string kSmv = kCase + "/corridor.smv";

// The value FDS prints with Fortran E13.6 (6 significant digits), read back.
double roundTo6(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.5e", v);
  return std::strtod(buf, nullptr);
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// ---- the bundled corridor case -----------------------------------------------------------------

TEST(FdsSmv, CorridorIndex) {
  const SmvCase c = readSmv(kSmv);
  EXPECT_EQ(c.chid, "corridor");
  EXPECT_EQ(c.fds_version, "FDS-6.9.1-0-g889da6a-release");
  EXPECT_DOUBLE_EQ(c.t_end, 120.0);
  ASSERT_EQ(c.meshes.size(), 1u);
  const MeshInfo& m = c.meshes[0];
  EXPECT_EQ(m.id, "CORRIDOR");
  EXPECT_EQ(m.ibar, 50);
  EXPECT_EQ(m.jbar, 10);
  EXPECT_EQ(m.kbar, 12);
  EXPECT_DOUBLE_EQ(m.hi.x, 10.0);
  EXPECT_DOUBLE_EQ(m.hi.z, 2.4);
  ASSERT_EQ(m.x.size(), 51u);
  EXPECT_NEAR(m.x[1], 0.2, 1e-12);
  // PL3D times from the file names (the .smv text says 10.3 for 10.03 s).
  ASSERT_GE(c.plot3d.size(), 6u);
  EXPECT_EQ(c.plot3d[0].smv_time_text, "10.3");
  EXPECT_DOUBLE_EQ(c.plot3d[0].time, 10.03);
  EXPECT_EQ(c.plot3d[0].quantities[2].label, "SOOT EXTINCTION COEFFICIENT");
  int soot = 0;
  for (const auto& s : c.smoke3d)
    if (s.exists && s.isSoot()) {
      ++soot;
      EXPECT_DOUBLE_EQ(s.mass_extinction, 8700.0);
    }
  EXPECT_EQ(soot, 1);
  const FdsCase fc(kSmv);
  const std::vector<double> expect = {10.03, 20.02, 30.01, 40.04, 60.01, 120.00};
  ASSERT_EQ(fc.times(Source::Plot3d).size(), expect.size());  // the .smv lists 10, 6 are bundled
  for (size_t i = 0; i < expect.size(); ++i) EXPECT_DOUBLE_EQ(fc.times(Source::Plot3d)[i], expect[i]);
  ASSERT_EQ(fc.times(Source::Smoke3d).size(), 121u);
  EXPECT_FLOAT_EQ(float(fc.times(Source::Smoke3d).front()), 0.0f);
  EXPECT_NEAR(fc.times(Source::Smoke3d).back(), 120.0, 1e-4);
}

// Per PLOT3D file, min/max of every quantity equal FDS's .q.bnd (printed with 6 significant digits).
TEST(FdsPlot3d, MinMaxEqualQBnd) {
  const SmvCase c = readSmv(kSmv);
  int files = 0;
  for (const Plot3dEntry& e : c.plot3d) {
    if (!e.exists) continue;
    ++files;
    const Plot3dData q = readPlot3d(e.file, 51, 11, 13);
    const auto bnd = readPlot3dBounds(e.file + ".bnd");
    ASSERT_GE(bnd.size(), 6u);
    for (int n = 0; n < 5; ++n) {
      const auto mm = q.minMax(n);
      EXPECT_EQ(roundTo6(mm[0]), bnd[size_t(n)][0]) << e.file << " quantity " << n + 1 << " min";
      EXPECT_EQ(roundTo6(mm[1]), bnd[size_t(n)][1]) << e.file << " quantity " << n + 1 << " max";
    }
    // Line 6: the "speed" |(q2, q3, q4)| FDS also bounds.
    float smin = kInfinity, smax = 0;
    for (size_t i = 0; i < q.nodes(); ++i) {
      const float s = std::sqrt(q.quantity(1)[i] * q.quantity(1)[i] + q.quantity(2)[i] * q.quantity(2)[i] +
                                q.quantity(3)[i] * q.quantity(3)[i]);
      smin = std::min(smin, s);
      smax = std::max(smax, s);
    }
    // (FDS's own float arithmetic for the speed: agree to the 6 printed digits)
    EXPECT_NEAR(smin, bnd[5][0], 6e-6 * bnd[5][0]) << e.file;
    EXPECT_NEAR(smax, bnd[5][1], 6e-6 * bnd[5][1]) << e.file;
    // The linear relation K = 8700·ρ_soot holds on the nodes.
    for (size_t i = 0; i < q.nodes(); ++i) ASSERT_NEAR(q.quantity(2)[i], 8700.0f * q.quantity(1)[i], 1e-4f * q.quantity(2)[i] + 1e-9f);
  }
  EXPECT_EQ(files, 6);
}

TEST(FdsPlot3d, XyzMatchesSmvGrid) {
  const SmvCase c = readSmv(kSmv);
  const XyzGrid g = readXyz(c.meshes[0].xyz_file);
  EXPECT_EQ(g.nx, 51);
  EXPECT_EQ(g.ny, 11);
  EXPECT_EQ(g.nz, 13);
  EXPECT_NEAR(g.x[50], 10.0f, 1e-5f);
  EXPECT_NEAR(g.z[size_t(51 * 11 * 12)], 2.4f, 1e-5f);
  for (int v : g.iblank) ASSERT_EQ(v, 1);
}

// At the instantaneous devices EXTi_* (cell values at the device point, written on the same time
// step as the PLOT3D dump), the imported PLOT3D extinction interpolated at the device point is
// within 5 % once the smoke is mixed (t >= 30 s).
TEST(FdsExtinction, MatchesInstantaneousDevicesAfter30s) {
  const FdsCase fc(kSmv);
  const Devc d = readDevc(kCase + "/corridor_devc.csv");
  const std::map<std::string, Vec3d> points = {
      {"EXTi_x2", {2.1, 1.1, 1.9}}, {"EXTi_x6", {6.1, 1.1, 1.9}}, {"EXTi_x9.5", {9.5, 1.1, 1.9}}};
  int checked = 0;
  double worst = 0;
  for (size_t dump = 0; dump < fc.times(Source::Plot3d).size(); ++dump) {
    const double t = fc.times(Source::Plot3d)[dump];
    const auto row = std::min_element(d.rows.begin(), d.rows.end(), [&](const auto& a, const auto& b) {
      return std::abs(a[0] - t) < std::abs(b[0] - t);
    });
    ASSERT_LT(std::abs((*row)[0] - t), 0.01) << "device row at the dump's time step";
    const ExtinctionField f = fc.extinction(Source::Plot3d, dump);
    for (const auto& [name, p] : points) {
      const int col = d.col(name);
      ASSERT_GE(col, 0) << name;
      const double dev = (*row)[size_t(col)];
      const double imp = f.extinctionAt(p);
      const double rel = std::abs(imp - dev) / dev;
      std::printf("  t = %7.2f s  %-10s device K = %7.4f  imported K = %7.4f  rel %+6.2f %%  V(C=3): %.3f vs %.3f m\n", t,
                  name.c_str(), dev, imp, 100.0 * (imp - dev) / dev, jinVisibility(float(dev)),
                  jinVisibility(float(imp)));
      if (t >= 30.0) {
        EXPECT_LT(rel, 0.05) << name << " at t = " << t;
        worst = std::max(worst, rel);
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 12);
  std::printf("  worst relative difference for t >= 30 s: %.2f %%\n", 100.0 * worst);
}

// PLOT3D and SMOKE3D agree at common times on interior nodes within the SMOKE3D byte quantisation:
// the soot byte equals NINT(254(1 − exp(−K_q·DX))) within one step, i.e. K_s3d lies within one byte
// step of K_q.
TEST(FdsExtinction, Plot3dAndSmoke3dAgreeOnInteriorNodes) {
  const FdsCase fc(kSmv, Smoke3dOptions{false});
  const auto& ts = fc.times(Source::Smoke3d);
  const SmvCase& c = fc.smv();
  const Smoke3dFile s3d(c.smoke3d[size_t(fc.smoke3dSootEntry(0))].file, 50, 10, 12);
  const double dx = 0.2;
  int common = 0, worst_byte = 0;
  double worst_dk = 0;
  for (size_t d = 0; d < fc.times(Source::Plot3d).size(); ++d) {
    const double t = fc.times(Source::Plot3d)[d];
    const auto it = std::min_element(ts.begin(), ts.end(), [&](double a, double b) { return std::abs(a - t) < std::abs(b - t); });
    if (std::abs(*it - t) > 0.01) continue;
    ++common;
    const size_t frame = size_t(it - ts.begin());
    const ExtinctionField kq = fc.extinction(Source::Plot3d, d);
    const ExtinctionField ks = fc.extinction(Source::Smoke3d, frame);
    const std::vector<uint8_t> bytes = s3d.decode(frame);
    const MeshField& mq = kq.meshes[0];
    const MeshField& ms = ks.meshes[0];
    for (int k = 1; k < 12; ++k)
      for (int j = 1; j < 10; ++j)
        for (int i = 1; i < 50; ++i) {
          const size_t id = mq.index(i, j, k);
          const double Kq = mq.values()[id];
          const int pred = int(std::lround(254.0 * (1.0 - std::exp(-Kq * dx))));
          const int b = bytes[id];
          worst_byte = std::max(worst_byte, std::abs(b - pred));
          // One byte step around b in K.
          const double lo = smoke3dByteToExtinction(uint8_t(std::max(b - 1, 0)), dx);
          const double hi = b + 1 >= 254 ? 1e30 : smoke3dByteToExtinction(uint8_t(b + 1), dx);
          EXPECT_GE(Kq, lo - 1e-6) << "t " << t << " node " << i << "," << j << "," << k;
          EXPECT_LE(Kq, hi + 1e-6) << "t " << t << " node " << i << "," << j << "," << k;
          worst_dk = std::max(worst_dk, std::abs(double(ms.values()[id]) - Kq));
        }
  }
  EXPECT_EQ(common, 6);
  EXPECT_LE(worst_byte, 1);
  std::printf("  %d common times, interior nodes: max |byte - NINT(254(1-exp(-K_q dx)))| = %d, max |K_s3d - K_q| = %.4f 1/m\n",
              common, worst_byte, worst_dk);
}

// The SMOKE3D wall fill: nodes on solid walls carry about half the gas value in the raw bytes; the
// filled field is close to PLOT3D there too.
TEST(FdsExtinction, Smoke3dWallFill) {
  const FdsCase raw(kSmv, Smoke3dOptions{false}), filled(kSmv, Smoke3dOptions{true});
  const size_t frame = 60;  // t = 60.01 s, PLOT3D dump 4
  ASSERT_NEAR(raw.times(Source::Smoke3d)[frame], 60.01, 0.01);
  const MeshField q = raw.extinction(Source::Plot3d, 4).meshes[0];
  const MeshField r = raw.extinction(Source::Smoke3d, frame).meshes[0];
  const MeshField f = filled.extinction(Source::Smoke3d, frame).meshes[0];
  std::vector<double> rr, rf;
  for (int j = 1; j < 10; ++j)
    for (int i = 1; i < 50; ++i) {  // ceiling nodes k = 12
      const size_t id = q.index(i, j, 12);
      rr.push_back(r.values()[id] / q.values()[id]);
      rf.push_back(f.values()[id] / q.values()[id]);
    }
  std::sort(rr.begin(), rr.end());
  std::sort(rf.begin(), rf.end());
  const double med_raw = rr[rr.size() / 2], med_fill = rf[rf.size() / 2];
  std::printf("  ceiling nodes at 60 s: median K_s3d/K_q raw %.3f, wall-filled %.3f\n", med_raw, med_fill);
  EXPECT_NEAR(med_raw, 0.5, 0.05);
  EXPECT_NEAR(med_fill, 1.0, 0.15);
}

// ---- a hand-made two-mesh case ---------------------------------------------------------------

TEST(FdsTwoMesh, ReadsAndInterpolatesWithoutSeam) {
  const fs::path dir = tempDir("two");
  const std::string smv = writeTwoMeshCase(dir);
  const FdsCase fc(smv);
  ASSERT_EQ(fc.smv().meshes.size(), 2u);
  EXPECT_EQ(fc.smv().meshes[1].id, "RIGHT");
  ASSERT_EQ(fc.times(Source::Plot3d).size(), 1u);
  EXPECT_DOUBLE_EQ(fc.times(Source::Plot3d)[0], 5.0);
  ASSERT_EQ(fc.times(Source::Smoke3d).size(), 2u);
  const ExtinctionField f = fc.extinction(Source::Plot3d, 0);
  ASSERT_EQ(f.meshes.size(), 2u);
  EXPECT_EQ(f.meshes[1].nx(), 11);
  const Bounds3 b = f.bounds();
  EXPECT_FLOAT_EQ(b.hi.x, 2.0f);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(0.0, 2.0), uy(0.0, 0.8), uz(0.0, 0.6);
  for (int n = 0; n < 2000; ++n) {
    const Vec3d p(ux(rng), uy(rng), uz(rng));
    ASSERT_NEAR(f.extinctionAt(p), linearK(p.x, p.y, p.z), 2e-5) << p.x << " " << p.y << " " << p.z;
  }
  // Across the seam at x = 1: continuous.
  for (double y : {0.05, 0.33, 0.71})
    for (double z : {0.02, 0.29, 0.55}) {
      const double a = f.extinctionAt(Vec3d(1.0 - 1e-7, y, z)), c = f.extinctionAt(Vec3d(1.0 + 1e-7, y, z));
      EXPECT_NEAR(a, c, 1e-5);
      EXPECT_NEAR(a, linearK(1.0, y, z), 2e-5);
    }
  EXPECT_EQ(f.extinctionAt(Vec3d(2.1, 0.4, 0.3)), 0.0f);  // outside every mesh
  // SMOKE3D (bytes written from the node values, no ghost-cell halving: wall fill off): frame 0 all
  // clear, frame 1 within the byte quantisation of the linear field.
  const FdsCase raw(smv, Smoke3dOptions{false});
  const ExtinctionField s0 = raw.extinction(Source::Smoke3d, 0);
  EXPECT_EQ(s0.maxValue(), 0.0f);
  const ExtinctionField s1 = raw.extinction(Source::Smoke3d, 1);
  // The wall fill leaves the shared face alone (its outside is the other mesh) and fills real walls.
  const ExtinctionField filled = fc.extinction(Source::Smoke3d, 1);
  const MeshField& l = filled.meshes[0];
  EXPECT_EQ(l.at(5, 2, 1), s1.meshes[0].at(5, 2, 1));  // on the seam x = 1
  EXPECT_EQ(l.at(0, 2, 1), s1.meshes[0].at(1, 2, 1));  // on the wall x = 0
  EXPECT_EQ(filled.meshes[1].at(10, 0, 6), s1.meshes[1].at(9, 1, 5));  // an edge/corner of the far wall
  for (int n = 0; n < 500; ++n) {
    const Vec3d p(ux(rng), uy(rng), uz(rng));
    const double K = linearK(p.x, p.y, p.z);
    const double dx = p.x < 1.0 ? 0.2 : 0.1;
    // One byte near b is ΔK = exp(K dx)/(254 dx); half a step of rounding.
    EXPECT_NEAR(s1.extinctionAt(p), K, 0.5 * std::exp(K * dx) / (254.0 * dx) + 1e-4);
  }
  // Time series interpolation between frames.
  const ExtinctionSeries series(raw, Source::Smoke3d);
  const Vec3d p(0.5, 0.4, 0.3);
  EXPECT_NEAR(series.extinctionAt(p, 2.5), 0.5 * s1.extinctionAt(p), 1e-6);
  fs::remove_all(dir);
}

// ---- errors ------------------------------------------------------------------------------------

TEST(FdsErrors, TruncatedPlot3d) {
  const fs::path dir = tempDir("trunc");
  const std::string f = (dir / "cut.q").string();
  {
    std::ifstream in(kCase + "/corridor_1_30p01.q", std::ios::binary);
    std::vector<char> b(100000);
    in.read(b.data(), std::streamsize(b.size()));
    std::ofstream(f, std::ios::binary).write(b.data(), std::streamsize(b.size()));
  }
  const std::string e = errorOf([&] { readPlot3d(f, 51, 11, 13); });
  EXPECT_NE(e.find("cut.q"), std::string::npos) << e;
  EXPECT_NE(e.find("record 3"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(FdsErrors, MismatchedGrid) {
  const std::string e = errorOf([&] { readPlot3d(kCase + "/corridor_1_30p01.q", 51, 11, 14); });
  EXPECT_NE(e.find("corridor_1_30p01.q"), std::string::npos) << e;
  EXPECT_NE(e.find("record 1"), std::string::npos) << e;
  EXPECT_NE(e.find("do not match"), std::string::npos) << e;
  // A case whose second mesh points at the first mesh's (coarser) .q file.
  const fs::path dir = tempDir("mismatch");
  const std::string smv = writeTwoMeshCase(dir);
  fs::copy_file(dir / "two_1_5p00.q", dir / "two_2_5p00.q", fs::copy_options::overwrite_existing);
  const FdsCase fc(smv);
  const std::string e2 = errorOf([&] { fc.extinction(Source::Plot3d, 0); });
  EXPECT_NE(e2.find("two_2_5p00.q"), std::string::npos) << e2;
  EXPECT_NE(e2.find("do not match"), std::string::npos) << e2;
  fs::remove_all(dir);
}

TEST(FdsErrors, Smoke3dVersionAndTruncation) {
  const fs::path dir = tempDir("s3d");
  const std::string f = (dir / "v1.s3d").string();
  writeS3d(f, 2, 2, 2, {{0.0f, std::vector<uint8_t>(27, 3)}}, /*version=*/1);
  std::string e = errorOf([&] { Smoke3dFile s(f); });
  EXPECT_NE(e.find("v1.s3d"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown SMOKE3D version 1"), std::string::npos) << e;
  // Truncated in the middle of the second frame.
  const std::string g = (dir / "cut.s3d").string();
  {
    std::ifstream in(kCase + "/corridor_1_1.s3d", std::ios::binary);
    std::vector<char> b(40 + 12 + 16 + 8 + 87 + 30);
    in.read(b.data(), std::streamsize(b.size()));
    std::ofstream(g, std::ios::binary).write(b.data(), std::streamsize(b.size()));
  }
  e = errorOf([&] { Smoke3dFile s(g, 50, 10, 12); });
  EXPECT_NE(e.find("cut.s3d"), std::string::npos) << e;
  EXPECT_NE(e.find("frame 2"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  // Grid of another mesh.
  e = errorOf([&] { Smoke3dFile s(kCase + "/corridor_1_1.s3d", 50, 10, 13); });
  EXPECT_NE(e.find("does not match"), std::string::npos) << e;
  // Corrupt RLE: decodes to the wrong length.
  std::vector<uint8_t> out(10);
  const uint8_t bad[] = {255, 7, 20};
  e = errorOf([&] { rleDecode(bad, 3, out.data(), out.size(), "x.s3d", "frame 1 RLE data"); });
  EXPECT_NE(e.find("frame 1"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(FdsErrors, SmvVersion) {
  const fs::path dir = tempDir("smv");
  const std::string smv = writeTwoMeshCase(dir);
  std::stringstream ss;
  ss << std::ifstream(smv).rdbuf();
  std::string text = ss.str();
  const auto pos = text.find("FDS-6.9.1");
  std::string old = text;
  old.replace(pos, 9, "FDS-5.5.3");
  std::ofstream(smv) << old;
  std::string e = errorOf([&] { readSmv(smv); });
  EXPECT_NE(e.find("two.smv"), std::string::npos) << e;
  EXPECT_NE(e.find("FDSVERSION"), std::string::npos) << e;
  EXPECT_NE(e.find("unsupported"), std::string::npos) << e;
  // A truncated PL3D entry.
  std::ofstream(smv) << text.substr(0, text.rfind("SOOT VISIBILITY"));
  e = errorOf([&] { readSmv(smv); });
  EXPECT_NE(e.find("PL3D"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  fs::remove_all(dir);
}

namespace {
// A .smv the FDS reader must refuse or read without crashing: the corridor's own with one line
// changed.
std::string smvWith(const std::string& name, const std::string& from, const std::string& to) {
  std::ifstream in(kCase + "/corridor.smv");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  const fs::path dir = tempDir(name);
  const std::string f = (dir / "corridor.smv").string();
  std::ofstream(f) << text;
  return f;
}
}  // namespace

TEST(FdsErrors, HugeGridCountsAreRefusedNotAllocated) {
  const std::string f = smvWith("gridmax", "   50   10   12    0", "   2147483647   10   12    0");
  const std::string e = errorOf([&] { readSmv(f); });
  EXPECT_NE(e.find("IBAR, JBAR, KBAR must be in [1, 100000]"), std::string::npos) << e;
  EXPECT_NE(e.find("line 228"), std::string::npos) << e;
  fs::remove_all(fs::path(f).parent_path());
}

TEST(FdsErrors, LongAndOddFileNamesInTheSmvAreReadAsNames) {
  // 30 000 characters of file name (std::regex overflowed its stack on these) and a mesh number
  // past int's range (std::stoi threw an error naming no file).
  const std::string f = smvWith("longname", " corridor_1.xyz", " corridor_" + std::string(30000, '1') + ".xyz");
  const SmvCase c = readSmv(f);
  EXPECT_EQ(c.meshes.size(), 1u);
  const std::string g = smvWith("longq", " corridor_1_10p03.q", " corridor_1_" + std::string(30000, '7') + "p03.q");
  const SmvCase d = readSmv(g);
  ASSERT_FALSE(d.plot3d.empty());
  EXPECT_NEAR(d.plot3d[0].time, 10.3, 1e-9);  // no time in an unreadable name: the .smv's own
  EXPECT_FALSE(d.plot3d[0].exists);
  fs::remove_all(fs::path(f).parent_path());
  fs::remove_all(fs::path(g).parent_path());
}
