#pragma once
// The Smokeview index file (`CHID.smv`, text) FDS writes beside its output: meshes (GRID, PDIM,
// TRNX/TRNY/TRNZ), the run's time span, the PLOT3D (PL3D), SMOKE3D (SMOKF3D/SMOKE3D) and grid (XYZ)
// file lists with their quantities. Layout as FDS 6.9.1 writes it (dump.f90), see
// ../shared/data/fds/FORMATS.md §5.
#include <array>
#include <string>
#include <vector>

#include "core/vecmath.h"

namespace smokevis::fds {

struct Quantity {
  std::string label;   // "SOOT EXTINCTION COEFFICIENT"
  std::string short_label;  // "ext_coef_C"
  std::string units;   // "1/m"
};

struct MeshInfo {
  std::string id;                 // GRID name
  int ibar = 0, jbar = 0, kbar = 0;  // cell counts
  Vec3d lo, hi;                   // PDIM XS,YS,ZS / XF,YF,ZF (world metres)
  Vec3d offset;                   // OFFSET (informational; PDIM/TRN* are absolute)
  std::vector<double> x, y, z;    // node coordinates X(0..IBAR), Y(0..JBAR), Z(0..KBAR) (TRN*)
  std::string xyz_file;           // absolute path, "" if none listed
};

struct Plot3dEntry {
  double time = 0;        // s, from the file name CHID_<m>_<sec>p<hh>.q (the .smv text is mis-formatted)
  std::string smv_time_text;
  int mesh = 0;           // 0-based
  std::string file;       // absolute path
  bool exists = false;
  std::array<Quantity, 5> quantities;
};

struct Smoke3dEntry {
  int mesh = 0;  // 0-based
  double mass_extinction = 0;  // m²/kg from the SMOKF3D line (0 for non-soot files); 8700 default
  std::string keyword;  // SMOKF3D (FDS >= 6.9) or SMOKE3D
  std::string file;     // absolute path
  bool exists = false;
  Quantity quantity;
  bool isSoot() const;  // SOOT DENSITY / rho_C
};

struct SmvCase {
  std::string file;  // the .smv path as given
  std::string dir;   // its directory (file names in the .smv are relative to it)
  std::string chid, title, fds_version;
  double t_begin = 0, t_end = 0;  // TIMES
  std::vector<MeshInfo> meshes;
  std::vector<Plot3dEntry> plot3d;
  std::vector<Smoke3dEntry> smoke3d;

  // Index of the PLOT3D quantity whose label/short label matches; -1 if none.
  static int findQuantity(const std::array<Quantity, 5>& q, const std::string& label_substring);
};

// Parses a .smv. Throws InputError(file, "line N (KEYWORD)", ...) on malformed entries, on a missing or
// unsupported FDSVERSION (FDS 6.x is supported), on inconsistent mesh blocks.
SmvCase readSmv(const std::string& file);

}  // namespace smokevis::fds
