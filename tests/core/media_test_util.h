#pragma once
// Helpers for media tests: in-memory OpenVDB grids and temporary .vdb files.
#include <filesystem>
#include <functional>
#include <string>

#include <openvdb/openvdb.h>

namespace smokevis::testing {

// A FloatGrid of nx*ny*nz voxels of edge `voxel` (m) whose voxel (0,0,0) has its CENTRE at
// `origin` + voxel/2 (the VDB convention of core/media.h), filled with f(world centre).
inline openvdb::FloatGrid::Ptr makeGrid(int nx, int ny, int nz, double voxel, const openvdb::Vec3d& origin,
                                        const std::function<float(const openvdb::Vec3d&)>& f,
                                        const std::string& name = "extinction") {
  openvdb::initialize();
  auto grid = openvdb::FloatGrid::create(0.0f);
  auto xf = openvdb::math::Transform::createLinearTransform(voxel);
  xf->postTranslate(origin + openvdb::Vec3d(0.5 * voxel));
  grid->setTransform(xf);
  grid->setName(name);
  auto acc = grid->getAccessor();
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const openvdb::Coord c(i, j, k);
        acc.setValue(c, f(xf->indexToWorld(c)));
      }
  return grid;
}

inline std::string tempDir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("smokevis_test_" + name);
  std::filesystem::create_directories(d);
  return d.string();
}

inline void writeGrids(const std::string& path, openvdb::GridPtrVec grids) {
  openvdb::io::File f(path);
  f.write(grids);
  f.close();
}

}  // namespace smokevis::testing
