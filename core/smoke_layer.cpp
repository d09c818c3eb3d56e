#include "core/smoke_layer.h"

#include <cmath>
#include <filesystem>

#include "core/error.h"

namespace smokevis {

openvdb::FloatGrid::Ptr smokeLayerGrid(const SmokeLayerParams& p, float depth) {
  openvdb::initialize();
  const bool soot = p.soot_density;
  auto grid = openvdb::FloatGrid::create(0.0f);
  grid->setName(soot ? "soot_density" : "extinction");
  grid->setGridClass(openvdb::GRID_FOG_VOLUME);
  const double h = p.voxel;
  auto xf = openvdb::math::Transform::createLinearTransform(h);
  // Voxel (0,0,0) is the cell [min, min + h]^3, its centre at min + h/2.
  xf->postTranslate(openvdb::Vec3d(p.corridor_min.x, p.corridor_min.y, p.corridor_min.z) + openvdb::Vec3d(0.5 * h));
  grid->setTransform(xf);
  const Vec3 ext = p.corridor_max - p.corridor_min;
  const int n[3] = {std::max(1, int(std::lround(ext.x / h))), std::max(1, int(std::lround(ext.y / h))),
                    std::max(1, int(std::lround(ext.z / h)))};
  const int across = p.length_axis == 0 ? 2 : 0;
  const float y_i = p.corridor_max.y - depth;
  const float L = ext[p.length_axis], W = ext[across];
  auto acc = grid->getAccessor();
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const openvdb::Vec3d c = xf->indexToWorld(openvdb::Coord(i, j, k));
        const float s = 1.0f / (1.0f + std::exp(-(float(c.y()) - y_i) / p.interface_thickness));
        if (s < 1e-4f) continue;
        const float u = (float(c[p.length_axis]) - p.corridor_min[p.length_axis]) / L;
        const float w = (float(c[across]) - p.corridor_min[across]) / W;
        const float along = 1.0f + p.gradient * (0.5f - u);
        const float rip = 1.0f + p.ripple * std::sin(2 * kPi * u * L / 3.1f) * std::sin(2 * kPi * w * W / 1.3f);
        float sigma = p.sigma_layer * s * along * rip;
        if (soot) sigma /= p.mass_extinction;
        acc.setValue(openvdb::Coord(i, j, k), std::max(0.0f, sigma));
      }
  grid->pruneGrid(0.0f);
  return grid;
}

std::vector<SmokeKeyframeFile> writeSmokeKeyframes(const SmokeLayerParams& p, const std::vector<float>& times,
                                                   const std::vector<float>& depths, const std::string& dir) {
  if (times.size() != depths.size() || times.empty())
    throw InputError("", "--times/--depths", "give as many layer depths as times (at least one)");
  for (size_t i = 0; i < depths.size(); ++i) {
    if (!(depths[i] >= 0) || depths[i] > p.corridor_max.y - p.corridor_min.y)
      throw InputError("", "--depths", "layer depth must be in [0, corridor height]");
    if (i > 0 && !(times[i] > times[i - 1])) throw InputError("", "--times", "times must increase strictly");
  }
  if (!(p.voxel > 0) || !(p.sigma_layer >= 0)) throw InputError("", "--voxel/--extinction", "expected positive values");
  std::filesystem::create_directories(dir);
  std::vector<SmokeKeyframeFile> out;
  for (size_t i = 0; i < times.size(); ++i) {
    auto g = smokeLayerGrid(p, depths[i]);
    // Half floats halve the file, but hold at most 65504 (above: Inf, which the loader refuses) and
    // keep their 11 bits only down to 6.1e-5. With the layer's peak in [0.0625, 65504] every value
    // that matters (above 1e-3 of the peak) is that precise; otherwise (a peak over 65504 /m, or soot
    // densities, extinction / 8700 ~ 6e-5 kg/m^3) the grid is written as full floats.
    float hi = 0;
    for (auto it = g->cbeginValueOn(); it; ++it) hi = std::max(hi, *it);
    g->setSaveFloatAsHalf(hi >= 0.0625f && hi <= 65504.0f);
    g->insertMeta("time_s", openvdb::FloatMetadata(times[i]));
    g->insertMeta("layer_depth_m", openvdb::FloatMetadata(depths[i]));
    const std::string path = (std::filesystem::path(dir) / ("smoke_" + std::to_string(i) + ".vdb")).string();
    openvdb::io::File f(path);
    f.setCompression(openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK);
    f.write({g});
    f.close();
    out.push_back({times[i], depths[i], path});
  }
  return out;
}

}  // namespace smokevis
