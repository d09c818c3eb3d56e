#pragma once
// Light selection and sampling for next-event estimation.
//
// Selection: one alias table (Walker 1977; Vose 1991) over "light primitives" — each point, spot and
// directional light is one entry, each emissive triangle of an area light is one entry — with
// probability proportional to emitted luminous flux (triangle: pi * A * L_v, one-sided). O(1) per
// sample whatever the number of lights, and the area-light pdf of a point on triangle t is simply
// pmf(t) / A(t) (uniform on the triangle), available in O(1) for MIS when a BSDF ray hits an
// emitter.
//
// A sample returns the irradiance contribution at a receiver (p, n) *without* visibility, divided
// by the sampling pdf:   E_s = L_e cos(theta_p) cos(theta_l) / (d^2 p_A)   (area),
//                        E_s = I(-w) cos(theta_p) / (d^2 pmf)               (point / spot),
//                        E_s = E_n cos(theta_p) / pmf                       (directional),
// so that E = <E_s * V>. The caller casts the shadow ray (origin offset from the receiver towards
// `target`; `target` is already offset from the emitter's surface).
#include <cstdint>
#include <vector>

#include "core/lights.h"
#include "core/scene.h"
#include "core/spectrum.h"
#include "core/vecmath.h"

namespace smokevis {

// Walker's alias method, built with Vose's algorithm (numerically stable, O(n)).
class AliasTable {
 public:
  AliasTable() = default;
  explicit AliasTable(const std::vector<double>& weights);
  // Index for a uniform u in [0,1); *pmf receives its probability.
  uint32_t sample(float u, float* pmf = nullptr) const;
  float pmf(uint32_t i) const { return pmf_[i]; }
  size_t size() const { return pmf_.size(); }
  bool empty() const { return pmf_.empty(); }

 private:
  std::vector<float> prob_;
  std::vector<uint32_t> alias_;
  std::vector<float> pmf_;
};

struct LightSample {
  Spectrum E;             // unoccluded irradiance contribution / pdf (see above), W m^-2 nm^-1
  Vec3 wi;                // unit direction receiver -> light
  float distance = 0;     // to the light point (infinity for directional)
  Vec3 target;            // shadow-ray end point (offset off an emitter surface; beyond the scene's
                          // bounding sphere for directional lights)
  float pdf = 0;          // solid-angle pdf for area lights (incl. selection); 0 for delta lights
  int32_t light = -1;     // index into Scene::lights
  bool delta = false;     // point, spot or directional
  bool infinite = false;  // directional: shadow ray to infinity along wi
};

// The same sample with its contribution left as a factor of the light's spectrum: E is
// *spectrum * scale, bit for bit (LightSampler::sample forms exactly that product), so a caller can
// fold the product into its own per-band loop and make no 41-band temporaries.
struct ScaledLightSample {
  const Spectrum* spectrum = nullptr;
  float scale = 0;
  Vec3 wi;
  float distance = 0;
  Vec3 target;
  float pdf = 0;
  int32_t light = -1;
  bool delta = false;
  bool infinite = false;
};

class LightSampler {
 public:
  explicit LightSampler(const Scene& scene);
  // Samples a light for a receiver at p with unit normal n (n facing the side that receives; pass
  // a zero normal for a volume point, then no cosine is applied). u_select picks the light, u the
  // point on an area light. Returns false when there is nothing to add (no light, back-facing,
  // below the horizon, zero pdf).
  bool sample(const Vec3& p, const Vec3& n, float u_select, Vec2 u, LightSample* ls) const;
  // The same, with E as spectrum x scale (see ScaledLightSample).
  bool sampleScaled(const Vec3& p, const Vec3& n, float u_select, Vec2 u, ScaledLightSample* ls) const;
  // Area-measure pdf of sampling a point on emissive triangle `tri` (selection included).
  float pdfArea(uint32_t tri) const { return tri < tri_pdf_area_.size() ? tri_pdf_area_[tri] : 0.0f; }
  // Solid-angle pdf at a receiver of a point on emissive triangle `tri`, seen at distance d under
  // the emitter cosine |cos_l|.
  float pdfSolidAngle(uint32_t tri, float distance, float abs_cos_light) const {
    return abs_cos_light > 0 ? pdfArea(tri) * distance * distance / abs_cos_light : 0.0f;
  }
  bool empty() const { return table_.empty(); }
  size_t primitiveCount() const { return table_.size(); }
  // Probability that light `l` is chosen (sum over its triangles for area lights).
  double lightPmf(int32_t l) const;

 private:
  struct Primitive {
    int32_t light;
    uint32_t tri;  // emissive triangle (area lights)
    Vec3 ng;       // its unit geometric normal (area lights)
  };
  const Scene& scene_;
  Vec3 scene_center_;
  float scene_radius_ = 0;
  AliasTable table_;
  std::vector<Primitive> prims_;
  std::vector<float> tri_pdf_area_;  // per mesh triangle; 0 for non-emitters
};

// Uniform point on a triangle (Turk / Osada et al. square-root parameterisation): barycentrics
// b1 = sqrt(u0)*(1-u1)... returned as the point.
inline Vec3 sampleTriangleUniform(const Vec3& p0, const Vec3& p1, const Vec3& p2, Vec2 u) {
  const float su = std::sqrt(u.x);
  const float b0 = 1.0f - su, b1 = u.y * su;
  return p0 * b0 + p1 * b1 + p2 * (1.0f - b0 - b1);
}

}  // namespace smokevis
