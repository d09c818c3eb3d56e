#pragma once
// Attaching a smoke keyframe (a .vdb density grid at a simulation time) to a held scene's medium.
// Called with the scene's work lock held; throws InputError for a bad file and leaves the scene
// unchanged on any failure.
#include "server/journal.h"
#include "server/scene_registry.h"

namespace smokevis::server {

void addKeyframeToScene(HeldScene& scene, const KeyframeRow& keyframe);

}  // namespace smokevis::server
