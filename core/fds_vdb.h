#pragma once
// FDS extinction fields → OpenVDB smoke keyframes, following the VDB convention of core/media.h:
// one openvdb::FloatGrid named "extinction" (1/m) per dump, world placement by the grid transform,
// values at voxel centres, background 0.
//
// The FDS node lattice becomes the voxel lattice: index (i,j,k) is the FDS node
// (X0 + i·h, Y0 + j·h, Z0 + k·h) with h the finest node spacing over all meshes and (X0,Y0,Z0) the
// lower corner of the union of the meshes. For one uniform mesh (and aligned multi-mesh cases of
// equal resolution) the voxels carry the FDS node values unchanged; otherwise (stretched grids,
// meshes of different resolution) each voxel takes the trilinear FDS value at its centre
// (ExtinctionField::extinctionAt). Trilinear sampling between voxel centres (BoxSampler) then
// reproduces FDS's own trilinear interpolation.
//
// Placement: world = R·p_fds + t, a rigid transform (rotation + translation; K is in 1/m, so a
// scale would change its meaning and is rejected). Default identity: FDS coordinates are scene
// metres, z up as in FDS.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <openvdb/openvdb.h>

#include "core/fds.h"
#include "core/media.h"

namespace smokevis::fds {

struct Placement {
  double r[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  double t[3] = {0, 0, 0};

  Vec3d apply(const Vec3d& p) const;
  bool isIdentity() const;
  // Composition: (this then next)(p) = next(this(p)).
  Placement then(const Placement& next) const;
  // Row-major 3x4 [R | t].
  std::vector<double> matrix3x4() const;

  // Spec, steps separated by ';', applied left to right to FDS points:
  //   identity | translate:x,y,z | rotate_x:deg | rotate_y:deg | rotate_z:deg |
  //   z_up_to_y_up (rotate_x:-90, (x,y,z) -> (x,z,-y)) | matrix:m00,m01,m02,m03,...,m23 (12 numbers)
  // Throws InputError(source, field, ...) on a malformed spec or a non-rigid matrix.
  static Placement parse(const std::string& spec, const std::string& source = "--transform",
                         const std::string& field = "");
  static Placement fromJson(const nlohmann::json& j, const std::string& file, const std::string& path);
};

struct VdbOptions {
  double voxel_size = 0;  // m; 0 = the finest FDS node spacing
};

// The dump as a VDB grid "extinction" (1/m) with the placement in its transform. Grid metadata:
// time (s), source (plot3d|smoke3d), units "1/m", fds_case (the string given, if not empty; files
// written by writeVdbKeyframes carry it relative to their folder). Calls openvdb::initialize().
openvdb::FloatGrid::Ptr extinctionToVdb(const ExtinctionField& field, const Placement& placement,
                                        const VdbOptions& options = {}, const std::string& case_name = "");

// Every dump of `source` as in-memory keyframes (core/media.h MediumKeyframe), time-ordered.
std::vector<MediumKeyframe> fdsKeyframes(const FdsCase& fds, Source source, const Placement& placement,
                                         const VdbOptions& options = {});

struct WrittenKeyframe {
  double time = 0;
  std::string file;  // file name, relative to the output directory
  size_t active_voxels = 0;
  float max_extinction = 0;
};

// Path of the case file `smv` relative to the folder `dir` (both resolved through symlinks, '/'
// separators), e.g. "../../../data/fds/corridor/corridor.smv"; the absolute path if there is no
// relative one (another root). What writeVdbKeyframes records as fds_case in keyframes.json and in
// every grid's metadata.
std::string caseRelativeTo(const std::string& smv, const std::string& dir);

// Writes one .vdb per dump (selected dumps: `dumps`, empty = all) into `out_dir`, and
// `out_dir/keyframes.json`:
//   {"format": "smokevis-keyframes/1", "grid": "extinction", "quantity": "extinction",
//    "units": "1/m", "source": ..., "fds_case": <the .smv relative to out_dir, caseRelativeTo>,
//    "transform": [12 numbers, row-major 3x4],
//    "keyframes": [{"time": 10.03, "vdb": "corridor_plot3d_0000_t10.03.vdb", "grid": "extinction"}, ...]}
// The "keyframes" array can be pasted into a scene medium's "keyframes" (docs/scene-format.md,
// core/media_loader.cpp) when the scene file sits in the output directory (paths are relative).
// Returns what it wrote. Throws InputError for FDS problems, std::runtime_error for I/O failures.
std::vector<WrittenKeyframe> writeVdbKeyframes(const FdsCase& fds, Source source, const Placement& placement,
                                               const std::string& out_dir, const VdbOptions& options = {},
                                               const std::vector<size_t>& dumps = {});

}  // namespace smokevis::fds
