#pragma once
// The zone kind of the volume records (docs/method.md "Spherical baseline"; issue 7 "Baseline"):
//   Adaptive        the 18-axis star-shaped zone of METHOD.md §3 (axis lengths from the geometry,
//                   cut by the rho test and the medium's variation)
//   SphereMin       a sphere of radius a R, R = min_i d_i over the surface hits d_i of the record's
//                   sphere samples (as MDIC), clamped to [rmin, rmax]
//   SphereHarmonic  a sphere of radius a R, R = n / sum_i 1/d_i (Ward's harmonic mean distance, as
//                   HMDIC), clamped to [rmin, rmax]
// a is Ward's accuracy (`--a`, CacheParams::a, default 0.2; Ward et al. 1988: a record serves where
// |x - x_i| / R_i < a).
// Both spheres use the same sampler, value model and placement as the adaptive zones; only the zone
// differs (no rho or medium cut).
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace smokevis {

enum class VolumeZone : uint8_t { Adaptive, SphereMin, SphereHarmonic };

// The command-line / study / STATS.json spelling: "adaptive", "sphere-min", "sphere-harmonic".
inline const char* volumeZoneName(VolumeZone z) {
  switch (z) {
    case VolumeZone::SphereMin: return "sphere-min";
    case VolumeZone::SphereHarmonic: return "sphere-harmonic";
    default: return "adaptive";
  }
}
inline constexpr VolumeZone kVolumeZones[] = {VolumeZone::Adaptive, VolumeZone::SphereMin, VolumeZone::SphereHarmonic};
inline constexpr const char* kVolumeZoneNames = "adaptive, sphere-min, sphere-harmonic";  // for messages

// std::nullopt for any other spelling.
inline std::optional<VolumeZone> parseVolumeZone(std::string_view s) {
  for (VolumeZone z : kVolumeZones)
    if (s == volumeZoneName(z)) return z;
  return std::nullopt;
}

// The zone's part of a cache key (cache/volume_methods.cpp, spatiotemporal_methods.cpp): the kind
// and, for the spheres, Ward's a (their radius a R); empty for the adaptive zones, so keys (and
// snapshots) written before the option existed still match.
inline std::string volumeZoneKeyToken(VolumeZone z, double a) {
  return z == VolumeZone::Adaptive ? std::string()
                                   : std::string(" zone=") + volumeZoneName(z) + " a=" + std::to_string(a);
}

}  // namespace smokevis
