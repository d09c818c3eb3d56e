#include "core/media_loader.h"

#include "core/error.h"

namespace smokevis {

// Placeholder until participating media land (issue 3): a scene that declares media is refused
// rather than silently rendered without its smoke.
void loadMediaSection(const nlohmann::json& media, const std::string& file, const std::string&, Scene&) {
  if (media.is_array() && media.empty()) return;
  throw InputError(file, "/media", "participating media are not supported by this build yet");
}

}  // namespace smokevis
