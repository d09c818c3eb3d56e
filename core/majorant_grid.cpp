#include "core/majorant_grid.h"

#include <algorithm>
#include <cmath>

namespace smokevis {

MajorantGrid::MajorantGrid(const Bounds3& bounds, int nx, int ny, int nz) : bounds_(bounds) {
  n_[0] = std::max(1, nx);
  n_[1] = std::max(1, ny);
  n_[2] = std::max(1, nz);
  const Vec3 d = bounds.diagonal();
  cell_ = {d.x / float(n_[0]), d.y / float(n_[1]), d.z / float(n_[2])};
}

MajorantGrid MajorantGrid::forVoxelSize(const Bounds3& bounds, float voxel_size, int super_voxel) {
  if (super_voxel <= 0 || !(voxel_size > 0)) return MajorantGrid(bounds, 1, 1, 1);
  const Vec3 d = bounds.diagonal();
  const float cell = voxel_size * float(super_voxel);
  int n[3];
  for (int a = 0; a < 3; ++a) n[a] = int(std::clamp(std::ceil(d[a] / cell), 1.0f, 256.0f));  // clamp before int
  return MajorantGrid(bounds, n[0], n[1], n[2]);
}

int MajorantGrid::addLayer(float initial) {
  layers_.emplace_back(size_t(n_[0]) * n_[1] * n_[2], initial);
  return int(layers_.size()) - 1;
}

void MajorantGrid::cellOf(const Vec3& p, int* x, int* y, int* z) const {
  int* out[3] = {x, y, z};
  for (int a = 0; a < 3; ++a) {
    const float f = cell_[a] > 0 ? (p[a] - bounds_.lo[a]) / cell_[a] : 0.0f;
    *out[a] = std::clamp(int(std::floor(f)), 0, n_[a] - 1);
  }
}

void MajorantGrid::stamp(int layer, const Bounds3& b, float value) {
  if (b.hi.x < bounds_.lo.x || b.hi.y < bounds_.lo.y || b.hi.z < bounds_.lo.z || b.lo.x > bounds_.hi.x ||
      b.lo.y > bounds_.hi.y || b.lo.z > bounds_.hi.z)
    return;
  int lo[3], hi[3];
  cellOf(b.lo, &lo[0], &lo[1], &lo[2]);
  cellOf(b.hi, &hi[0], &hi[1], &hi[2]);
  std::vector<float>& m = layers_[layer];
  for (int z = lo[2]; z <= hi[2]; ++z)
    for (int y = lo[1]; y <= hi[1]; ++y)
      for (int x = lo[0]; x <= hi[0]; ++x) {
        float& c = m[cellIndex(x, y, z)];
        c = std::max(c, value);
      }
}

void MajorantGrid::stampGrid(int layer, const openvdb::FloatGrid& grid, float scale) {
  const openvdb::math::Transform& xf = grid.transform();
  const float background = grid.background() * scale;
  if (background > 0) stamp(layer, bounds_, background);
  auto worldBox = [&](const openvdb::CoordBBox& ib) {
    // Trilinear support: a value at index c influences samples within (c - 1, c + 1).
    const openvdb::Vec3d a = ib.min().asVec3d() - openvdb::Vec3d(1.0), b = ib.max().asVec3d() + openvdb::Vec3d(1.0);
    Bounds3 w;
    for (int i = 0; i < 8; ++i) {
      const openvdb::Vec3d c((i & 1) ? b.x() : a.x(), (i & 2) ? b.y() : a.y(), (i & 4) ? b.z() : a.z());
      const openvdb::Vec3d p = xf.indexToWorld(c);
      w.expand(Vec3(float(p.x()), float(p.y()), float(p.z())));
    }
    // Guard against float rounding in the world <-> cell mapping.
    const Vec3 pad = cell_ * 1e-4f;
    w.lo -= pad;
    w.hi += pad;
    return w;
  };
  // Leaf nodes: stamp per voxel (values at voxel centres), active or not.
  for (auto leaf = grid.tree().cbeginLeaf(); leaf; ++leaf) {
    for (auto v = leaf->cbeginValueAll(); v; ++v) {
      const float val = *v * scale;
      if (val <= 0 || val <= background) continue;
      const openvdb::Coord c = v.getCoord();
      stamp(layer, worldBox(openvdb::CoordBBox(c, c)), val);
    }
  }
  // Tiles (values of internal/root nodes spanning many voxels).
  auto it = grid.tree().cbeginValueAll();
  it.setMaxDepth(int(openvdb::FloatTree::DEPTH) - 2);  // voxels (leaf level) were done above
  for (; it; ++it) {
    const float val = *it * scale;
    if (val <= 0 || val <= background) continue;
    openvdb::CoordBBox bb;
    it.getBoundingBox(bb);
    stamp(layer, worldBox(bb), val);
  }
}

float MajorantGrid::maxValue(int i0, int i1, float w) const {
  float m = 0;
  for (int z = 0; z < n_[2]; ++z)
    for (int y = 0; y < n_[1]; ++y)
      for (int x = 0; x < n_[0]; ++x) m = std::max(m, value(i0, i1, w, x, y, z));
  return m;
}

}  // namespace smokevis
