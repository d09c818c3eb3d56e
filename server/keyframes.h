#pragma once
// Attaching a smoke keyframe (a .vdb density grid at a simulation time) to a held scene's medium.
// Called with the scene's work lock held (no job renders while a medium changes); the medium's
// keyframe list and HeldScene::keyframes change together under HeldScene::keyframe_mutex, so
// ListScenes, which reads both without the work lock, never sees one without the other.
#include <functional>
#include <string>

#include "server/journal.h"
#include "server/scene_registry.h"

namespace smokevis {
class Medium;
}

namespace smokevis::server {

// The medium `name` of the scene ("" = its first). Throws PreconditionError (no medium, or a
// homogeneous one) or NotFoundError (no such name, listing the names).
Medium& keyframeMedium(HeldScene& scene, const std::string& name);

// InputError(file, "file", "not an OpenVDB file ...") unless `file` starts with VDB's magic number.
void requireVdbMagic(const std::string& file);

enum class KeyframeAttach {
  Added,        // the medium has a new keyframe
  Listed,       // the same smoke as one of the scene JSON's keyframes: medium unchanged, now listed as added
  AlreadyHeld,  // the same smoke as a keyframe added before: nothing changed
};

// Reads and validates `read_from` (default: keyframe.file) completely, then adds the grid to the
// medium and records `keyframe` (its medium by its real name) in scene.keyframes. Keyframe times of
// a medium are unique: with `refuse_different`, a time the medium already holds (from the scene
// JSON or added before) is an InputError naming the time and the medium unless the grid is the
// same smoke (then Listed or AlreadyHeld). Without it (journal replay at a restart, in insertion
// order) the later keyframe replaces the earlier, as it did before the restart. Throws InputError
// for a bad file; leaves the scene unchanged on any failure.
// `persist` (AddKeyframe: move the file into place and journal the row) runs, for Added and
// Listed only, once the medium holds the keyframe (so a grid the medium refuses is never
// journaled, to be replayed at every restart); if it throws, the keyframe is taken out again and
// the scene is as it was, so the daemon never holds smoke that a restart would not bring back.
KeyframeAttach addKeyframeToScene(HeldScene& scene, const KeyframeRow& keyframe, const std::string& read_from = "",
                                  bool refuse_different = true, const std::function<void()>& persist = {});

// Largest keyframe time accepted (s): keyframe times are single-precision floats in the media.
inline constexpr double kMaxKeyframeTime = 1e9;

}  // namespace smokevis::server
