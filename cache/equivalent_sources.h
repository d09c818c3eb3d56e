#pragma once
// Equivalent point sources (METHOD.md 2.4; seed slides "Sources ponctuelles equivalentes").
// A record's Monte Carlo samples become point sources from which irradiance anywhere near the record
// is re-estimated without new paths:
//   E(p, n) = sum_i I_i(omega'_i) (n . omega'_i) / d'_i^2 * V(x_i, p),  omega'_i = (x_i - p)/d'_i,
// with the 1/N of the estimator folded into I_i. Kinds:
//  * Isotropic (indirect hemisphere sample i, uniform or cosine pdf): I_i = L_i d_i^2 / (N pdf(omega_i)),
//    so at p = x_R the term is exactly the estimator's L_i cos/(N pdf).
//  * Reflector (the same sample, default for hits on surfaces): the hit point is a patch of a
//    Lambertian surface, whose *radiance* towards p is the same in every direction, so its intensity
//    follows the patch's cosine: I(omega') = I_i (n_i . -omega') / (n_i . -omega_i). This is the
//    direction-dependent I^eq_i(omega') of the slides; the isotropic form overestimates E when p
//    moves (measured: +6% mean at 0.7 of an axis in a rho = 0.5 box; docs/method.md). Only hits
//    more grazing than kReflectorMinCos (cache/record_sampling.h) stay isotropic.
//  * Emitter (a point drawn on an area light with area pdf p_A, M samples): Lambertian,
//    I(omega') = L_e (n_e . -omega') / (M p_A): exact for the sample point wherever p moves.
//  * PointLight (a point/spot light): the light itself, I(omega') = the light's spectral intensity
//    in direction -omega' (IES/cone profile re-evaluated), so spot edges move correctly.
//  * Directional (sun): irradiance on a plane normal to the beam, `dir` = towards the light.
// Direct (light) and indirect (hemisphere) sources are kept apart ([choice] METHOD 2.4), so the V
// term of direct sources captures hard shadow boundaries.
// In smoke a direct source's intensity carries the transmittance tau(x_R, x_i) from the record
// (cache/record_sampling.cpp). evaluateVisible re-evaluates it at p, once per light, at the light's
// representative point y_l (its sources' intensity-weighted centroid; the sun: far along its
// direction): E_l(p) x tau(p, y_l) / tau(x_R, y_l) ([choice] docs/method.md "Surface records in
// smoke"). Frozen, it made the axis fits' curvature wrong: the absorbing corridor's surface ARIC
// image was +3.7 % too bright away from the emitters (10 seeds).
//
// Translational derivatives with frozen visibility, along a tangent direction a (n . a = 0), for an
// isotropic source at d = x_i - x_R, r = |d| (derived in research/literature.md 1.2 [D]; re-derived
// and checked here: E(s) = I (n.d) |d - s a|^-3):
//   dE/ds = 3 I (n.d)(a.d) / r^5,   d2E/ds2 = 3 I (n.d) (5 (a.d)^2 / r^2 - 1) / r^5.
// Tilting the normal n(alpha) = cos(alpha) n + sin(alpha) a (frozen visibility, clamped cosine):
//   dE/dalpha = sum I (a . omega)/r^2,   d2E/dalpha2 = -sum I (n . omega)/r^2 = -E (no clamping).
#include <cstdint>
#include <memory>
#include <vector>

#include "core/geometry.h"
#include "core/scene.h"
#include "core/spectrum.h"
#include "core/vecmath.h"

namespace smokevis {

enum class EqKind : uint8_t { Isotropic, Reflector, Emitter, PointLight, Directional };

struct EquivalentSource {
  Vec3 pos;      // source position (Directional: unit direction towards the light)
  Vec3 normal;   // Isotropic: surface normal at x_i facing the record (for the ray offset);
                 // Emitter: emitting side's unit normal
  Spectrum I;    // see the kinds above (1/N folded in); PointLight: scale applied to the light's intensity
  int32_t light = -1;  // scene light index (PointLight / Emitter / Directional), -1 for indirect
  EqKind kind = EqKind::Isotropic;
  bool visible_at_origin = true;  // V(x_i, x_R): false for a light sample occluded at the record
  bool direct() const { return light >= 0; }
};

// The end of a sun's transmittance march from o: far along `dir` (unit, towards the light), beyond
// the scene's bounds.
Vec3 directionalFarPoint(const Scene& scene, const Vec3& o, const Vec3& dir);

class EquivalentSources {
 public:
  EquivalentSources() = default;
  EquivalentSources(const Scene* scene, const RayTracer* tracer) : scene_(scene), tracer_(tracer) {}

  void clear() {
    src_.clear();
    smoke_.clear();
  }
  // Turns the per-light transmittance re-evaluation on (call once every source has been added):
  // `origin` is the point the direct sources' tau was computed from (the record's offset origin).
  void setSmoke(const std::vector<std::shared_ptr<Medium>>* media, float time, const Vec3& origin);
  void add(const EquivalentSource& s) { src_.push_back(s); }
  const std::vector<EquivalentSource>& sources() const { return src_; }
  std::vector<EquivalentSource>& sources() { return src_; }

  // Unoccluded contribution of source i at (p, n) (W m^-2 nm^-1); `cos_out` gets n.omega' (>0 lit).
  Spectrum term(const EquivalentSource& s, const Vec3& p, const Vec3& n) const;
  // E(p, n) with frozen visibility: every source visible at the record's origin counts (all of
  // them if `origin_visible_only` is false).
  Spectrum evaluate(const Vec3& p, const Vec3& n, bool origin_visible_only = true) const;
  // E(p, n) with visibility V(x_i, p) for every direct source and for the `vis_mask` indirect ones
  // (vis_mask[i] true = test this source; null = test all). *rays counts shadow rays.
  Spectrum evaluateVisible(const Vec3& p, const Vec3& n, const std::vector<uint8_t>* vis_mask,
                           uint64_t* rays) const;

  // Analytic Taylor coefficients at (x, n) along tangent direction a (frozen visibility, sources
  // visible at the origin):
  // translational dE/ds, d2E/ds2 and rotational dE/dalpha, d2E/dalpha2.
  void derivatives(const Vec3& x, const Vec3& n, const Vec3& a, Spectrum* d1, Spectrum* d2, Spectrum* r1,
                   Spectrum* r2) const;

  // Mask selecting the `k` indirect sources with the largest photometric contribution at (x, n):
  // the ones whose occlusion can change E noticeably (the [choice] that bounds the rho test's cost).
  std::vector<uint8_t> importantIndirect(const Vec3& x, const Vec3& n, int k) const;

 private:
  bool visibleFrom(const EquivalentSource& s, const Vec3& p, const Vec3& n) const;
  // tau(o, y_l) / tau_ref_l for light slot `slot` (slots: the lights that have direct sources).
  const Spectrum& smokeRatio(int slot, const Vec3& o) const;
  struct LightSmoke {
    Vec3 y;             // representative point y_l
    Spectrum tau_ref;   // tau(x_R, y_l)
  };
  const std::vector<std::shared_ptr<Medium>>* media_ = nullptr;
  float time_ = 0;
  std::vector<LightSmoke> smoke_;
  std::vector<int> slot_of_source_;        // source i -> its light's slot, -1 = none (indirect)
  // Per evaluateVisible call, computed on first use (so one object is not shared between threads;
  // each record builds its own).
  mutable std::vector<Spectrum> ratio_;
  mutable std::vector<uint8_t> ratio_ready_;
  const Scene* scene_ = nullptr;
  const RayTracer* tracer_ = nullptr;
  std::vector<EquivalentSource> src_;
};

}  // namespace smokevis
