#pragma once
// PLOT3D output of FDS: the grid file `CHID_<m>.xyz` and the solution files `CHID_<m>_<s>p<hh>.q`
// (5 node-centred quantities, each node the mean of the up-to-8 gas cells around it, FDS's
// CORNER_VALUE), plus the `.q.bnd` min/max text FDS writes beside each `.q`.
// Byte layouts: ../shared/data/fds/FORMATS.md §6 (FDS 6.9.1 dump.f90).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace smokevis::fds {

struct Plot3dData {
  std::string file;
  int nx = 0, ny = 0, nz = 0;  // node counts (IBAR+1, JBAR+1, KBAR+1)
  std::vector<float> values;   // 5·nx·ny·nz floats, Fortran order (i fastest, then j, k, quantity)

  size_t nodes() const { return size_t(nx) * size_t(ny) * size_t(nz); }
  size_t index(int i, int j, int k) const { return size_t(i) + size_t(nx) * (size_t(j) + size_t(ny) * size_t(k)); }
  const float* quantity(int n) const { return values.data() + size_t(n) * nodes(); }
  float at(int n, int i, int j, int k) const { return quantity(n)[index(i, j, k)]; }
  std::array<float, 2> minMax(int n) const;
};

// Reads a .q file. If expect_n* > 0 the header must match (the mesh's IBAR+1 ...). Throws InputError
// naming the file and the record on truncation, wrong record count/length, or a grid mismatch.
Plot3dData readPlot3d(const std::string& file, int expect_nx = -1, int expect_ny = -1, int expect_nz = -1);

// `.q.bnd`: 5 lines `min max` (quantities 1..5) and a 6th for the "speed" |(q2,q3,q4)|.
std::vector<std::array<double, 2>> readPlot3dBounds(const std::string& file);

struct XyzGrid {
  std::string file;
  int nx = 0, ny = 0, nz = 0;
  std::vector<float> x, y, z;   // per node, Fortran order
  std::vector<int32_t> iblank;  // 0 if all 8 cells around the node are solid
};
XyzGrid readXyz(const std::string& file);

}  // namespace smokevis::fds
