#pragma once
// An FDS case as smoke for smokevis: per dump time, the soot extinction coefficient K (1/m) on the
// FDS node grid of every mesh, placed by the meshes' .smv bounds, with trilinear interpolation
// across meshes (FDS node values on a shared mesh face already average the neighbour's cells, so
// there is no seam).
//
//   PLOT3D  (.q):   K = the EXTINCTION COEFFICIENT quantity, or Km·(SOOT DENSITY) if only the density
//                   was dumped (Km from the SMOKF3D line, FDS default 8700 m²/kg).
//   SMOKE3D (.s3d): K = −ln(1 − b/254)/DX (FORMATS.md §7.2), every frame. SMOKE3D averages ghost cells
//                   in, so nodes on a solid wall carry about ½ the gas value; by default
//                   (Smoke3dOptions::wall_fill) a boundary node whose outside is not another mesh takes
//                   the value of its inward neighbour node instead, like PLOT3D's gas-only mean.
//
// Visibility is derived from K (C/K, Jin), never by interpolating FDS's node-averaged VISIBILITY,
// which is the mean of 8 cell values of C/K and not C/K_node (FORMATS.md §6.1).
#include <string>
#include <vector>

#include "core/fds_smv.h"
#include "core/vecmath.h"

namespace smokevis::fds {

enum class Source { Plot3d, Smoke3d };
const char* sourceName(Source s);
Source parseSource(const std::string& s);  // "plot3d" | "smoke3d"; throws InputError

// Node values of one mesh.
class MeshField {
 public:
  MeshField() = default;
  MeshField(const MeshInfo& mesh, std::vector<float> values);

  int nx() const { return int(x_.size()); }
  int ny() const { return int(y_.size()); }
  int nz() const { return int(z_.size()); }
  const std::vector<double>& x() const { return x_; }
  const std::vector<double>& y() const { return y_; }
  const std::vector<double>& z() const { return z_; }
  const Vec3d& lo() const { return lo_; }
  const Vec3d& hi() const { return hi_; }
  const std::vector<float>& values() const { return v_; }
  std::vector<float>& values() { return v_; }
  size_t index(int i, int j, int k) const { return size_t(i) + size_t(nx()) * (size_t(j) + size_t(ny()) * size_t(k)); }
  float at(int i, int j, int k) const { return v_[index(i, j, k)]; }
  bool contains(const Vec3d& p) const {
    return p.x >= lo_.x && p.x <= hi_.x && p.y >= lo_.y && p.y <= hi_.y && p.z >= lo_.z && p.z <= hi_.z;
  }
  // Trilinear interpolation of the node values; p must be inside (clamped otherwise).
  float sample(const Vec3d& p) const;
  double minSpacing() const;

 private:
  struct Axis {
    double origin = 0, inv_step = 0;  // inv_step > 0 for a uniform axis
  };
  static Axis makeAxis(const std::vector<double>& c);
  static int cell(const std::vector<double>& c, const Axis& a, double p, double* t);
  std::vector<double> x_, y_, z_;
  Axis ax_, ay_, az_;
  Vec3d lo_, hi_;
  std::vector<float> v_;
};

// Extinction coefficient K (1/m) of one dump, all meshes. Coordinates are FDS coordinates (metres).
class ExtinctionField {
 public:
  double time = 0;  // s
  Source source = Source::Plot3d;
  std::vector<MeshField> meshes;

  // Trilinear K at p; the first mesh (in .smv order) containing p; 0 outside every mesh.
  float extinctionAt(const Vec3d& p) const;
  float extinctionAt(const Vec3& p) const { return extinctionAt(Vec3d(p)); }
  Bounds3 bounds() const;
  float maxValue() const;
};

// Visibility of a sign through homogeneous extinction K, FDS style: C / max(K, C/V_max)
// (Jin; FDS dump.f90 VISIBILITY with EC_LL = C/MAXIMUM_VISIBILITY). C = 3 reflecting, 8 emitting.
inline float jinVisibility(float K, float C = 3.0f, float v_max = 30.0f) {
  return C / std::max(K, C / v_max);
}

struct Smoke3dOptions {
  bool wall_fill = true;  // see the header comment
};

class FdsCase {
 public:
  // Reads the .smv, checks every listed .xyz against TRN*, indexes the PLOT3D dumps (times present
  // for every mesh) and the soot SMOKE3D files. Throws InputError.
  explicit FdsCase(const std::string& smv_file, Smoke3dOptions s3d = {});

  const SmvCase& smv() const { return smv_; }
  // Dump times with data for every mesh (s, increasing).
  const std::vector<double>& times(Source s) const { return s == Source::Plot3d ? plot3d_times_ : smoke3d_times_; }
  bool has(Source s) const { return !times(s).empty(); }
  // The extinction field of dump `dump` (index into times(s)). Reads the files; throws InputError.
  ExtinctionField extinction(Source s, size_t dump) const;
  // PLOT3D entry (index into smv().plot3d) of a dump and mesh.
  const Plot3dEntry& plot3dEntry(size_t dump, int mesh) const { return smv_.plot3d[plot3d_index_[dump][size_t(mesh)]]; }
  // Soot SMOKE3D entry of a mesh (index into smv().smoke3d), -1 if none.
  int smoke3dSootEntry(int mesh) const { return s3d_entry_[size_t(mesh)]; }
  // Mass extinction coefficient Km (m²/kg) used for soot density → K on a mesh.
  double massExtinction(int mesh) const;

 private:
  SmvCase smv_;
  Smoke3dOptions s3d_opts_;
  std::vector<double> plot3d_times_, smoke3d_times_;
  std::vector<std::vector<size_t>> plot3d_index_;  // [dump][mesh] -> smv_.plot3d index
  std::vector<int> s3d_entry_;                     // [mesh] -> smv_.smoke3d index or -1
  std::vector<std::vector<size_t>> s3d_frame_;     // [dump][mesh] -> frame index in that mesh's file
};

// All dumps of one source in memory, with linear interpolation in time (clamped at the ends).
class ExtinctionSeries {
 public:
  ExtinctionSeries() = default;
  ExtinctionSeries(const FdsCase& c, Source s);
  explicit ExtinctionSeries(std::vector<ExtinctionField> frames);
  const std::vector<ExtinctionField>& frames() const { return frames_; }
  std::vector<double> times() const;
  float extinctionAt(const Vec3d& p, double t) const;

 private:
  std::vector<ExtinctionField> frames_;
};

}  // namespace smokevis::fds
