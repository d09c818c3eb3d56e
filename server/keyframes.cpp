#include "server/keyframes.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>

#include "core/error.h"
#include "core/media.h"
#include "server/util.h"

namespace smokevis::server {
namespace {

// The shortest decimal that reads back as `t` (100.00001, not 100.000010000000003).
std::string shortestDecimal(double t) {
  char buf[40];
  for (int digits = 6; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, t);
    if (std::strtod(buf, nullptr) == t) break;
  }
  return buf;
}

}  // namespace

Medium& keyframeMedium(HeldScene& scene, const std::string& name) {
  auto& media = scene.scene->media;
  if (media.empty())
    throw PreconditionError("scene '" + scene.id + "' has no participating medium to add a smoke keyframe to");
  Medium* m = nullptr;
  std::string names;
  for (const auto& x : media) {
    names += (names.empty() ? "" : ", ") + x->name();
    if (name.empty() ? !m : x->name() == name) m = x.get();
  }
  if (!m) throw NotFoundError("scene '" + scene.id + "' has no medium '" + name + "' (it has: " + names + ")");
  if (m->isHomogeneous())
    throw PreconditionError("medium '" + m->name() + "' is homogeneous; keyframes need a heterogeneous (VDB) medium");
  return *m;
}

namespace {
// Same voxels, values, background and transform: the same smoke.
bool sameGrid(const openvdb::FloatGrid& a, const openvdb::FloatGrid& b) {
  if (a.transform() != b.transform() || a.background() != b.background() ||
      a.activeVoxelCount() != b.activeVoxelCount())
    return false;
  auto acc = b.getConstAccessor();
  for (auto it = a.cbeginValueOn(); it; ++it)
    if (!acc.isValueOn(it.getCoord()) || acc.getValue(it.getCoord()) != *it) return false;
  return true;
}
}  // namespace

void requireVdbMagic(const std::string& file) {
  // OpenVDB files start with the magic number 0x56444220 ("VDB ", little-endian; openvdb/io/io.h).
  std::ifstream in(file, std::ios::binary);
  unsigned char magic[8] = {0};
  in.read(reinterpret_cast<char*>(magic), 8);
  if (in.gcount() != 8 || !(magic[0] == 0x20 && magic[1] == 0x42 && magic[2] == 0x44 && magic[3] == 0x56))
    throw InputError(file, "file", "not an OpenVDB file (bad magic number)");
}

KeyframeAttach addKeyframeToScene(HeldScene& scene, const KeyframeRow& k, const std::string& read_from,
                                  bool refuse_different, const std::function<void()>& persist) {
  const std::string file = read_from.empty() ? k.file : read_from;
  requireVdbMagic(file);
  Medium& m = keyframeMedium(scene, k.medium);
  // Reads and validates the grid completely (finite, >= 0, background 0) before the medium changes.
  MediumKeyframe kf = Medium::readKeyframe(file, k.grid.empty() ? "extinction" : k.grid, float(k.time));
  KeyframeRow row = k;
  row.medium = m.name();
  auto& held = scene.keyframes;
  auto sameRow = [&](const KeyframeRow& x) { return x.medium == row.medium && float(x.time) == kf.time; };
  if (refuse_different) {
    std::shared_lock<std::shared_mutex> lock(scene.keyframe_mutex);
    for (const MediumKeyframe& x : m.keyframes()) {
      if (x.time != kf.time) continue;
      if (!sameGrid(*x.grid, *kf.grid))
        throw InputError("", "KeyframeBegin.time",
                         "medium '" + m.name() + "' of scene '" + scene.id + "' already has a keyframe at t=" +
                             shortestDecimal(k.time) +
                             " s with other smoke; keyframes are never replaced: to change existing smoke, load the "
                             "scene under a new scene id and add its keyframes there");
      // The same smoke again (a retried or repeated upload): nothing changes.
      if (std::any_of(held.begin(), held.end(), sameRow)) return KeyframeAttach::AlreadyHeld;
      lock.unlock();
      std::unique_lock<std::shared_mutex> write(scene.keyframe_mutex);
      held.push_back(std::move(row));  // one of the scene JSON's, now also listed as added
      if (persist) {
        try {
          persist();
        } catch (...) {
          held.pop_back();
          throw;
        }
      }
      return KeyframeAttach::Listed;
    }
  }
  std::unique_lock<std::shared_mutex> lock(scene.keyframe_mutex);
  const float time = kf.time;
  m.addKeyframe(std::move(kf));  // may still refuse the grid (InputError): nothing changed then
  // A replayed row that replaces an earlier one (an old journal) replaces it in the list too.
  held.erase(std::remove_if(held.begin(), held.end(), sameRow), held.end());
  held.push_back(std::move(row));
  // Persisted only once the medium holds it: a grid that breaks the medium (refused, or worse)
  // never reaches the journal, where every restart would replay it. If persisting fails, the
  // keyframe comes out again (with refuse_different the time was new, so removing it restores
  // the medium), and the daemon holds nothing the journal does not.
  if (persist) {
    try {
      persist();
    } catch (...) {
      held.pop_back();
      m.removeKeyframe(time);
      throw;
    }
  }
  // The caches see the new keyframe through the scene's media at the next job; a CacheState hook
  // for incremental lifetime extension (issue 8) plugs in here.
  return KeyframeAttach::Added;
}

}  // namespace smokevis::server
