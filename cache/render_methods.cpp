#include "cache/render_methods.h"

#include "core/error.h"

namespace smokevis {

// The cache implementations replace this with their own state (issue 4, 7, 8).
struct CacheState {};
std::shared_ptr<CacheState> makeCacheState() { return std::make_shared<CacheState>(); }

std::vector<std::string> availableMethods() { return {"pt"}; }

static void requireKnown(const std::string& method) {
  for (const auto& m : availableMethods())
    if (m == method) return;
  std::string have;
  for (const auto& m : availableMethods()) have += (have.empty() ? "" : ", ") + m;
  throw InputError("", "method", "unknown method '" + method + "'; available: " + have);
}

MethodResult renderWithMethod(const std::string& method, const Scene& scene, const RayTracer& tracer,
                              const Camera& camera, const RenderSettings& settings, const CacheParams&,
                              CacheState*, const ProgressCallback& progress) {
  requireKnown(method);
  MethodResult r;
  RenderStats st;
  r.image = renderPathTraced(scene, tracer, camera, settings, &st, progress);
  r.stats = {{"method", method}, {"wall_seconds", st.wall_seconds}, {"rays", st.rays},
             {"nonfinite_rejected", st.nonfinite_rejected}};
  return r;
}

}  // namespace smokevis
