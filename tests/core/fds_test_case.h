#pragma once
// A hand-made FDS 6 case for tests: two meshes side by side in x (0.2 m and 0.1 m cells), a linear
// extinction field K = linearK(x, y, z) (reproduced exactly by trilinear interpolation on any
// grid), one PLOT3D dump at t = 5.00 s and a two-frame SMOKE3D soot file per mesh. Also a reader for
// the bundled case's device CSV.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

namespace smokevis::fds_test {

namespace fs = std::filesystem;

inline fs::path tempDir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("smokevis_fds_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// ---- the bundled case's device file (CHID_devc.csv: a units line, a quoted names line, rows) --

struct Devc {
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;
  int col(const std::string& n) const {
    for (size_t i = 0; i < names.size(); ++i)
      if (names[i] == n) return int(i);
    return -1;
  }
};

inline Devc readDevc(const std::string& file) {
  std::ifstream in(file);
  Devc d;
  std::string line;
  std::getline(in, line);  // units
  std::getline(in, line);
  std::stringstream ss(line);
  for (std::string t; std::getline(ss, t, ',');) {
    t.erase(std::remove(t.begin(), t.end(), '"'), t.end());
    d.names.push_back(t);
  }
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \r") == std::string::npos) continue;
    std::stringstream ls(line);
    std::vector<double> r;
    for (std::string t; std::getline(ls, t, ',');) r.push_back(std::stod(t));
    d.rows.push_back(r);
  }
  return d;
}


// ---- writing hand-made FDS files -------------------------------------------------------------

inline void putRecord(std::ofstream& o, const void* p, int32_t n) {
  o.write(reinterpret_cast<const char*>(&n), 4);
  o.write(reinterpret_cast<const char*>(p), n);
  o.write(reinterpret_cast<const char*>(&n), 4);
}

inline void writeQ(const std::string& f, int nx, int ny, int nz, const std::vector<float>& q5) {
  std::ofstream o(f, std::ios::binary);
  const int32_t h[3] = {nx, ny, nz};
  putRecord(o, h, 12);
  const float z[4] = {0, 0, 0, 0};
  putRecord(o, z, 16);
  putRecord(o, q5.data(), int32_t(q5.size() * 4));
}

inline std::vector<uint8_t> rleEncode(const std::vector<uint8_t>& in) {  // smvv.f90 RLE
  std::vector<uint8_t> out;
  size_t i = 0;
  while (i < in.size()) {
    size_t n = 1;
    while (i + n < in.size() && in[i + n] == in[i] && n < 254) ++n;
    if (n >= 4) {
      out.insert(out.end(), {255, in[i], uint8_t(n)});
    } else {
      for (size_t k = 0; k < n; ++k) out.push_back(in[i]);
    }
    i += n;
  }
  return out;
}

inline void writeS3d(const std::string& f, int ib, int jb, int kb, const std::vector<std::pair<float, std::vector<uint8_t>>>& fr,
              int version = 0) {
  std::ofstream o(f, std::ios::binary);
  const int32_t h[8] = {1, version, 0, ib, 0, jb, 0, kb};
  putRecord(o, h, 32);
  for (const auto& [t, bytes] : fr) {
    putRecord(o, &t, 4);
    const std::vector<uint8_t> enc = rleEncode(bytes);
    const int32_t n[2] = {int32_t(bytes.size()), int32_t(enc.size())};
    putRecord(o, n, 8);
    putRecord(o, enc.data(), int32_t(enc.size()));
  }
}

struct HandMesh {
  std::string id;
  int ib, jb, kb;
  double xs, xf, ys, yf, zs, zf;
  std::vector<double> node(int axis) const {
    const int n = axis == 0 ? ib : axis == 1 ? jb : kb;
    const double a = axis == 0 ? xs : axis == 1 ? ys : zs, b = axis == 0 ? xf : axis == 1 ? yf : zf;
    std::vector<double> v;
    for (int i = 0; i <= n; ++i) v.push_back(a + (b - a) * i / n);
    return v;
  }
};

// A linear extinction field: trilinear interpolation reproduces it exactly on any grid.
inline double linearK(double x, double y, double z) { return 0.5 + 0.8 * x + 0.3 * y + 0.6 * z; }

// Two meshes side by side in x (different resolutions), PLOT3D at t = 5.00 s and SMOKE3D (2 frames).
inline std::string writeTwoMeshCase(const fs::path& dir) {
  fs::create_directories(dir);
  const std::vector<HandMesh> meshes = {{"LEFT", 5, 4, 3, 0.0, 1.0, 0.0, 0.8, 0.0, 0.6},
                                        {"RIGHT", 10, 8, 6, 1.0, 2.0, 0.0, 0.8, 0.0, 0.6}};
  std::ofstream smv(dir / "two.smv");
  smv << "TITLE\n two meshes\n\nFDSVERSION\nFDS-6.9.1-0-g889da6a-release\n\nCHID\n two\n\nNMESHES\n  2\n\n"
         "TIMES\n          0.000          5.000\n\n";
  for (size_t m = 0; m < meshes.size(); ++m) {
    const HandMesh& h = meshes[m];
    char buf[256];
    smv << "OFFSET\n      0.00000      0.00000      0.00000\n\n";
    std::snprintf(buf, sizeof buf, "GRID   %s\n%5d%5d%5d%5d\n\n", h.id.c_str(), h.ib, h.jb, h.kb, 0);
    smv << buf;
    std::snprintf(buf, sizeof buf, "PDIM\n%14.5f%14.5f%14.5f%14.5f%14.5f%14.5f%14.5f%14.5f%14.5f\n\n", h.xs, h.xf, h.ys,
                  h.yf, h.zs, h.zf, 0.0, 0.0, 0.0);
    smv << buf;
    for (int a = 0; a < 3; ++a) {
      smv << "TRN" << char('X' + a) << "\n    0\n";
      const auto v = h.node(a);
      for (size_t i = 0; i < v.size(); ++i) {
        std::snprintf(buf, sizeof buf, "%5d%14.5f\n", int(i), v[i]);
        smv << buf;
      }
      smv << "\n";
    }
  }
  for (size_t m = 0; m < meshes.size(); ++m) {
    const HandMesh& h = meshes[m];
    const auto X = h.node(0), Y = h.node(1), Z = h.node(2);
    const int nx = h.ib + 1, ny = h.jb + 1, nz = h.kb + 1, n = nx * ny * nz;
    std::vector<float> q(size_t(5 * n));
    std::vector<uint8_t> b0(size_t(n), 0);
    std::vector<uint8_t> b1(size_t(n), 0);
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const size_t id = size_t(i + nx * (j + ny * k));
          const double K = linearK(X[size_t(i)], Y[size_t(j)], Z[size_t(k)]);
          q[id] = 20.0f;                                  // TEMPERATURE
          q[size_t(n) + id] = float(K / 8700.0);          // SOOT DENSITY
          q[size_t(2 * n) + id] = float(K);               // EXTINCTION COEFFICIENT
          q[size_t(3 * n) + id] = float(3.0 / std::max(K, 0.1));  // VISIBILITY
          q[size_t(4 * n) + id] = 0.0f;                   // HRRPUV
          const double dx = X[1] - X[0];
          b1[id] = uint8_t(std::lround(254.0 * (1.0 - std::exp(-K * dx))));
        }
    const std::string mesh = std::to_string(m + 1);
    writeQ((dir / ("two_" + mesh + "_5p00.q")).string(), nx, ny, nz, q);
    writeS3d((dir / ("two_" + mesh + "_1.s3d")).string(), h.ib, h.jb, h.kb, {{0.0f, b0}, {5.0f, b1}});
    smv << "SMOKF3D" << std::setw(6) << (m + 1) << "   8700.000\n two_" << mesh
        << "_1.s3d\n SOOT DENSITY\n rho_C\n kg/m3\n";
    smv << "PL3D        5.0" << std::setw(6) << (m + 1) << "\n two_" << mesh << "_5p00.q\n";
    for (const char* l : {" TEMPERATURE\n temp\n C\n", " SOOT DENSITY\n rho_C\n kg/m3\n",
                          " SOOT EXTINCTION COEFFICIENT\n ext_coef_C\n 1/m\n", " SOOT VISIBILITY\n VIS_C\n m\n",
                          " HRRPUV\n hrrpuv\n kW/m3\n"})
      smv << l;
  }
  return (dir / "two.smv").string();
}

}  // namespace smokevis::fds_test
