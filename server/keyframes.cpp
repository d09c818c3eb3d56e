#include "server/keyframes.h"

#include <fstream>

#include "core/error.h"
#include "core/media.h"
#include "server/util.h"

namespace smokevis::server {

void addKeyframeToScene(HeldScene& scene, const KeyframeRow& k) {
  // OpenVDB files start with the magic number 0x56444220 ("VDB ", little-endian; openvdb/io/io.h).
  {
    std::ifstream in(k.file, std::ios::binary);
    unsigned char magic[8] = {0};
    in.read(reinterpret_cast<char*>(magic), 8);
    if (in.gcount() != 8 || !(magic[0] == 0x20 && magic[1] == 0x42 && magic[2] == 0x44 && magic[3] == 0x56))
      throw InputError("keyframe", "file", "not an OpenVDB file (bad magic number)");
  }
  auto& media = scene.scene->media;
  if (media.empty())
    throw PreconditionError("scene '" + scene.id + "' has no participating medium to add a smoke keyframe to");
  Medium* m = nullptr;
  std::string names;
  for (const auto& x : media) {
    names += (names.empty() ? "" : ", ") + x->name();
    if (k.medium.empty() ? !m : x->name() == k.medium) m = x.get();
  }
  if (!m) throw NotFoundError("scene '" + scene.id + "' has no medium '" + k.medium + "' (it has: " + names + ")");
  if (m->isHomogeneous())
    throw PreconditionError("medium '" + m->name() + "' is homogeneous; keyframes need a heterogeneous (VDB) medium");
  // Reads and validates the grid completely (finite, >= 0, background 0) before the medium changes.
  MediumKeyframe kf = Medium::readKeyframe(k.file, k.grid.empty() ? "extinction" : k.grid, float(k.time));
  m->addKeyframe(std::move(kf));
  // The caches see the new keyframe through the scene's media at the next job; a CacheState hook
  // for incremental lifetime extension (issue 8) plugs in here.
}

}  // namespace smokevis::server
