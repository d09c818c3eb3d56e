#pragma once
// Procedural smoke keyframes: a hot smoke layer under the ceiling of a corridor that descends with
// time (the two-zone picture of compartment fires: a smoke layer of roughly uniform extinction above
// an interface, clear air below). Used by `smokevis smoke-keyframes`, the smoke-corridor scene and
// the tests. Grids follow the VDB convention of core/media.h.
//
//   sigma(x, y, z) = sigma_layer * s((y - y_i) / delta) * (1 + gradient * (1 - u) - gradient / 2)
//                    * (1 + ripple * sin(2 pi u L / 3.1 m) * sin(2 pi w W / 1.3 m))
//   s(v) = 1 / (1 + exp(-v)) (logistic interface of thickness ~ delta), y_i = ceiling - depth,
//   u in [0,1] along the corridor (0 at the smoke source end), w in [0,1] across it.
// Voxels where s < 1e-4 are left inactive (sparse grid, empty majorant cells below the layer).
#include <string>
#include <vector>

#include <openvdb/openvdb.h>

#include "core/vecmath.h"

namespace smokevis {

struct SmokeLayerParams {
  Vec3 corridor_min{0, 0, 0};       // world box of the corridor (m)
  Vec3 corridor_max{2, 2.5f, 20};
  int length_axis = 2;              // 0 = x, 2 = z (y is up)
  float voxel = 0.125f;             // voxel edge (m)
  float sigma_layer = 0.5f;         // extinction in the layer (1/m) at the reference wavelength
  float interface_thickness = 0.08f;  // delta (m)
  float gradient = 0.4f;            // relative density drop from the source end to the far end
  float ripple = 0.1f;              // relative amplitude of a smooth spatial ripple
  bool soot_density = false;        // write "soot_density" (kg/m^3, sigma / mass_extinction)
  float mass_extinction = 8700.0f;
};

// The grid for a layer of the given depth below the ceiling (m).
openvdb::FloatGrid::Ptr smokeLayerGrid(const SmokeLayerParams& p, float depth);

struct SmokeKeyframeFile {
  float time;
  float depth;
  std::string path;
};
// Writes one .vdb per (time, depth) into dir as smoke_<index>.vdb (16-bit half floats on disk);
// returns the files written.
std::vector<SmokeKeyframeFile> writeSmokeKeyframes(const SmokeLayerParams& p, const std::vector<float>& times,
                                                   const std::vector<float>& depths, const std::string& dir);

}  // namespace smokevis
