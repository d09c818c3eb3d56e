#include "cache/spatiotemporal_cache.h"

namespace smokevis {

void SpatioTemporalStats::add(const SpatioTemporalStats& o) {
  records_created += o.records_created;
  records_reused += o.records_reused;
  records_extended += o.records_extended;
  records_closed += o.records_closed;
  evaluations += o.evaluations;
  shortened_visibility += o.shortened_visibility;
  shortened_photometry += o.shortened_photometry;
  queries += o.queries;
  nonfinite_rejected += o.nonfinite_rejected;
  instant_seconds.insert(instant_seconds.end(), o.instant_seconds.begin(), o.instant_seconds.end());
}

nlohmann::json SpatioTemporalStats::toJson() const {
  return {{"records_created", records_created},
          {"records_reused", records_reused},
          {"records_extended", records_extended},
          {"records_closed", records_closed},
          {"evaluations", evaluations},
          {"shortened_visibility", shortened_visibility},
          {"shortened_photometry", shortened_photometry},
          {"queries", queries},
          {"nonfinite_rejected", nonfinite_rejected},
          {"instant_seconds", instant_seconds}};
}

}  // namespace smokevis
