#include "server/keyframes.h"

#include <fstream>

#include "core/error.h"
#include "server/util.h"

namespace smokevis::server {

void addKeyframeToScene(HeldScene& scene, const KeyframeRow& k) {
  // OpenVDB files start with the 64-bit magic 0x56444220 ("VDB " little-endian) (openvdb/io/io.h).
  std::ifstream in(k.file, std::ios::binary);
  unsigned char magic[8] = {0};
  in.read(reinterpret_cast<char*>(magic), 8);
  if (in.gcount() != 8 || !(magic[0] == 0x20 && magic[1] == 0x42 && magic[2] == 0x44 && magic[3] == 0x56))
    throw InputError("keyframe", "file", "not an OpenVDB file (bad magic number)");
  if (scene.scene->media.empty())
    throw PreconditionError("scene '" + scene.id + "' has no participating medium to add a smoke keyframe to");
  // The medium's keyframe API (core/media.h, issue 3) is not in this build yet.
  throw PreconditionError("this build cannot add keyframes to a medium yet (core/media keyframes not available)");
}

}  // namespace smokevis::server
