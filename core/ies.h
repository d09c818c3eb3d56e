#pragma once
// IES LM-63 photometric data (candela distribution). Angles follow LM-63 Type C photometry:
// vertical angle gamma from the nadir (0 = straight down the luminaire's photometric axis), horizontal
// angle C counter-clockwise seen from above, C = 0 along the luminaire's +x axis.
#include <memory>
#include <string>
#include <vector>

#include "core/vecmath.h"

namespace smokevis {

struct IesProfile {
  std::string file;
  std::vector<double> vertical_deg;    // gamma, increasing (0..90, 0..180 or 90..180)
  std::vector<double> horizontal_deg;  // C, increasing (0; 0..90; 0..180; 0..360)
  std::vector<std::vector<double>> candela;  // [horizontal][vertical], cd, multipliers applied
  double lumens_per_lamp = -1;               // from the file (-1 = absolute photometry)
  double total_lumens = 0;                   // integral of the distribution, lm

  // Intensity in cd for a direction given in the luminaire's local frame, where local -z is the
  // nadir (gamma = 0) and local +x is C = 0. Bilinear interpolation, symmetric extension per LM-63.
  double candelaAt(const Vec3& local_dir) const;
  double candelaAt(double gamma_deg, double c_deg) const;
  double maxCandela() const;
};

// Parses an LM-63-1995/2002 file. Throws InputError naming the file and the offending field.
std::shared_ptr<IesProfile> loadIes(const std::string& path);

}  // namespace smokevis
