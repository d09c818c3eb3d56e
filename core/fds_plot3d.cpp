#include "core/fds_plot3d.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/fortran_records.h"

namespace smokevis::fds {
namespace {

void readDims(FortranRecordReader& r, const std::string& what, int* nx, int* ny, int* nz) {
  std::vector<char> rec;
  r.read(rec, what, 12);
  *nx = loadLE<int32_t>(rec.data());
  *ny = loadLE<int32_t>(rec.data() + 4);
  *nz = loadLE<int32_t>(rec.data() + 8);
  if (*nx < 1 || *ny < 1 || *nz < 1 || int64_t(*nx) * *ny * *nz > (int64_t(1) << 31) / 20)
    throw InputError(r.file(), "record 1 (" + what + ")",
                     "implausible node counts " + std::to_string(*nx) + " x " + std::to_string(*ny) + " x " +
                         std::to_string(*nz));
}

}  // namespace

std::array<float, 2> Plot3dData::minMax(int n) const {
  const float* q = quantity(n);
  const auto mm = std::minmax_element(q, q + nodes());
  return {*mm.first, *mm.second};
}

Plot3dData readPlot3d(const std::string& file, int enx, int eny, int enz) {
  FortranRecordReader r(file);
  Plot3dData d;
  d.file = file;
  readDims(r, "PLOT3D header NX NY NZ", &d.nx, &d.ny, &d.nz);
  if ((enx > 0 && d.nx != enx) || (eny > 0 && d.ny != eny) || (enz > 0 && d.nz != enz))
    throw InputError(file, "record 1 (PLOT3D header NX NY NZ)",
                     "node counts " + std::to_string(d.nx) + " x " + std::to_string(d.ny) + " x " +
                         std::to_string(d.nz) + " do not match the mesh in the .smv (" + std::to_string(enx) + " x " +
                         std::to_string(eny) + " x " + std::to_string(enz) + ")");
  std::vector<char> rec;
  r.read(rec, "PLOT3D mach, alpha, Re, time", 16);
  const int64_t n = int64_t(d.nodes());
  r.read(rec, "PLOT3D data, 5 quantities", 20 * n);
  if (!r.atEnd())
    throw InputError(file, "record 4", "unexpected data after the 3 PLOT3D records (" +
                                           std::to_string(r.fileSize() - r.position()) + " bytes): not an FDS .q file");
  d.values.resize(size_t(5 * n));
  std::memcpy(d.values.data(), rec.data(), rec.size());
  for (size_t i = 0; i < d.values.size(); ++i)
    if (!std::isfinite(d.values[i]))
      throw InputError(file, "record 3 (PLOT3D data)",
                       "non-finite value at quantity " + std::to_string(i / size_t(n) + 1) + ", node " +
                           std::to_string(i % size_t(n)));
  return d;
}

std::vector<std::array<double, 2>> readPlot3dBounds(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file, "", "cannot open the .q.bnd file");
  std::vector<std::array<double, 2>> b;
  int line_no = 0;
  for (std::string l; std::getline(in, l);) {
    ++line_no;
    std::istringstream is(l);
    double a, c;
    if (!(is >> a)) continue;
    if (!(is >> c)) throw InputError(file, "line " + std::to_string(line_no), "expected 'min max'");
    b.push_back({a, c});
  }
  if (b.size() < 5) throw InputError(file, "", "expected at least 5 lines 'min max', found " + std::to_string(b.size()));
  return b;
}

XyzGrid readXyz(const std::string& file) {
  FortranRecordReader r(file);
  XyzGrid g;
  g.file = file;
  readDims(r, "PLOT3D grid header NX NY NZ", &g.nx, &g.ny, &g.nz);
  const size_t n = size_t(g.nx) * size_t(g.ny) * size_t(g.nz);
  std::vector<char> rec;
  r.read(rec, "X, Y, Z, IBLANK", int64_t(16 * n));
  g.x.resize(n);
  g.y.resize(n);
  g.z.resize(n);
  g.iblank.resize(n);
  std::memcpy(g.x.data(), rec.data(), 4 * n);
  std::memcpy(g.y.data(), rec.data() + 4 * n, 4 * n);
  std::memcpy(g.z.data(), rec.data() + 8 * n, 4 * n);
  std::memcpy(g.iblank.data(), rec.data() + 12 * n, 4 * n);
  return g;
}

}  // namespace smokevis::fds
