#pragma once
// FDS case -> .vdb smoke keyframes for the client: shared by `smokevis fds2vdb` (cmd_fds.cpp) and
// `smokevis keyframe add SCENE --fds CASE.smv` (cmd_remote.cpp), so both convert alike.
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/fds_vdb.h"

namespace smokevis::client {

struct FdsConvertOptions {
  std::string smv, source = "plot3d", transform = "identity";
  double voxel = 0;           // 0 = the finest FDS cell
  bool raw_walls = false;     // SMOKE3D: keep ghost-cell-halved wall values
  std::vector<double> times;  // only the dumps nearest these (empty = every dump)
};

// --source, --transform, --voxel, --times, --raw-walls.
void addFdsConvertOptions(CLI::App* cmd, FdsConvertOptions& o);

// Writes one .vdb per selected dump and keyframes.json into out_dir (core/fds_vdb.h); throws
// InputError for FDS problems.
std::vector<fds::WrittenKeyframe> convertFdsCase(const FdsConvertOptions& o, const std::string& out_dir);

}  // namespace smokevis::client
