#pragma once
// Majorant grid: a coarse world-space grid of super-voxels, each holding an upper bound of the
// medium's reference extinction over the cell, one layer per keyframe. At time t between keyframes
// i0 and i1 with weight w the field is (1 - w) f_i0 + w f_i1 <= (1 - w) M_i0 + w M_i1, so the blended
// layer bound is a valid (and tight) majorant at every instant. Traversed along rays with a 3D DDA
// (Amanatides & Woo 1987, "A Fast Voxel Traversal Algorithm") by MajorantIterator (core/media.h);
// pbrt-v4's MajorantGrid / DDAMajorantIterator follow the same idea. Empty cells (bound 0) cost a
// DDA step and no density lookups.
#include <cstdint>
#include <vector>

#include <openvdb/openvdb.h>

#include "core/vecmath.h"

namespace smokevis {

class MajorantGrid {
 public:
  // A grid of nx * ny * nz cells over `bounds` (world space).
  MajorantGrid(const Bounds3& bounds, int nx, int ny, int nz);
  // Chooses a resolution of about `super_voxel` voxels (of voxel size `voxel_size`, metres) per
  // cell, at most 256 per axis; super_voxel <= 0 gives a single cell (a global majorant).
  static MajorantGrid forVoxelSize(const Bounds3& bounds, float voxel_size, int super_voxel);

  // Adds a layer (all cells = `initial`); returns its index.
  int addLayer(float initial = 0.0f);
  // Raises the bound of every cell overlapping the world box to at least `value`.
  void stamp(int layer, const Bounds3& world_box, float value);
  // Stamps every value of `grid` (active or not, voxels and tiles) with its trilinear support (one
  // voxel around its centre), times `scale`, into `layer`. Also stamps the background everywhere.
  void stampGrid(int layer, const openvdb::FloatGrid& grid, float scale);

  const Bounds3& bounds() const { return bounds_; }
  int resolution(int axis) const { return n_[axis]; }
  Vec3 cellSize() const { return cell_; }
  int layers() const { return int(layers_.size()); }
  size_t cellIndex(int x, int y, int z) const { return (size_t(z) * n_[1] + y) * n_[0] + x; }
  // Bound of cell (x,y,z) on the blend (1 - w) layer i0 + w layer i1.
  float value(int i0, int i1, float w, int x, int y, int z) const {
    const size_t c = cellIndex(x, y, z);
    return w <= 0.0f ? layers_[i0][c] : (w >= 1.0f ? layers_[i1][c] : (1.0f - w) * layers_[i0][c] + w * layers_[i1][c]);
  }
  // Cell containing world point p (clamped to the grid).
  void cellOf(const Vec3& p, int* x, int* y, int* z) const;
  // Maximum bound over all cells of the blend.
  float maxValue(int i0, int i1, float w) const;

 private:
  Bounds3 bounds_;
  int n_[3] = {1, 1, 1};
  Vec3 cell_;
  std::vector<std::vector<float>> layers_;
};

}  // namespace smokevis
