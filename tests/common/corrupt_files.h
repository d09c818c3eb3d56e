#pragma once
// Input files that kill their reader, for the tests of the child-process check (core/input_check.h).
#include <filesystem>
#include <fstream>

namespace smokevis::testing {

// A copy of a bundled FDS keyframe with one byte changed (offset 9359, 0x00 -> 0xb1): reading it
// corrupts OpenVDB's heap ("malloc(): corrupted top size", abort). Found by fuzzing.
inline std::filesystem::path writeHeapCorruptingVdb(const std::filesystem::path& out) {
  namespace fs = std::filesystem;
  fs::create_directories(out.parent_path());
  fs::copy_file(fs::path(SMOKEVIS_SOURCE_DIR) / "scenes/fds-corridor/smoke/corridor_plot3d_0002_t30.01.vdb", out,
                fs::copy_options::overwrite_existing);
  std::fstream f(out, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(9359);
  f.put(char(0xb1));
  return out;
}

// The bundled smoke corridor copied into `dir` with its keyframe smoke_1.vdb replaced by that file;
// returns the scene file. Copying scenes/smoke-corridor/smoke_1.vdb over it makes the scene whole.
inline std::filesystem::path writeSceneWithHeapCorruptingKeyframe(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  const fs::path src = fs::path(SMOKEVIS_SOURCE_DIR) / "scenes/smoke-corridor";
  fs::create_directories(dir);
  for (const char* f : {"scene.json", "smoke_0.vdb", "smoke_2.vdb"})
    fs::copy_file(src / f, dir / f, fs::copy_options::overwrite_existing);
  writeHeapCorruptingVdb(dir / "smoke_1.vdb");
  return dir / "scene.json";
}

}  // namespace smokevis::testing
