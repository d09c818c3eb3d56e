#pragma once
// Rendered visibility of a sign (METHOD.md §5, "Rendered"): what the observer actually sees.
//
// Given a rendered spectral image and the camera that made it, the sign's surface (the triangles of
// one scene object) is projected into the image. Two pixel masks follow:
//   * sign     — pixel centres at least `sign_erode_px` inside the projected outline, so pixels that
//                straddle the edge (a mix of sign and surround) are left out;
//   * surround — an annulus outside the outline, from `gap_px` to `gap_px + width` pixels, where
//                width = `annulus_width_px`, or `annulus_width_rel` · sqrt(projected sign area).
// Luminances are means over the masks (cd/m², K_m ∫ V(λ) L_λ dλ per pixel, core/spectrum.h):
//   L_sign, L_bg, Weber contrast  C = (L_sign − L_bg) / L_bg,
// with the threshold δ_c configurable (default 0.05, which matches Jin's C = 3 through Koschmieder's
// law: ln(1/0.05) ≈ 3.0; literature.md §3.1, §3.4). The image is a Monte Carlo estimate, so C is
// one too: from K independent renders of the view (different seeds) its standard error σ_C is
// estimated (renderedContrast below), and the decision is
//   visible        iff |C| − z σ_C ≥ δ_c,
//   not visible    iff |C| + z σ_C < δ_c,
//   indeterminate  otherwise, or when a mask is mostly dark (its variance cannot be estimated),
//   no signal      when sign and surround are both darker than the floor,
// with z = ContrastParams::decision_z (default 2). Only "visible" counts as visible (ASET, report):
// for life safety a sign that cannot be shown visible is not visible. docs/visibility-rendered.md.
//
// Veiling luminance (Koschmieder's "airlight", the path radiance of the line of sight): a pixel's
// radiance is L = τ·L_s + L_v, where τ is the (spectral) transmittance from the eye to the first
// surface seen through the pixel, L_s the radiance that surface sends towards the eye (in the same
// smoky, lit scene), and L_v the light scattered into the line of sight by the smoke between them.
// We define the veiling luminance as L_v = L − τ·L_s (luminance of the spectral difference), averaged
// over each mask. It is what "fills in" the sign's contrast:
//   C = C_0 · τ̄ L_s,bg / (τ̄ L_s,bg + L_v,bg)  when τ and L_v are the same over sign and surround,
// with C_0 the contrast of the surfaces themselves. The estimator is in study/sign_view.h (it needs
// the path tracer for L_s and the medium for τ); this file holds the image-side math.
#include <cstdint>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/film.h"
#include "core/scene.h"
#include "core/vecmath.h"

namespace smokevis {

// The sign's emitting or reflecting surface in world space: the triangles of one scene object.
struct SignSurface {
  std::string object;          // object name in the scene
  uint32_t object_index = 0;   // index into Scene::object_names
  std::vector<Vec3> vertices;  // 3 per triangle
  Vec3 centroid;               // area-weighted
  Vec3 normal;                 // area-weighted unit normal (front = the triangles' winding)
  float area = 0;              // m²
  int triangleCount() const { return int(vertices.size() / 3); }
};

// Collects the triangles of the object named `object_name`. Throws InputError(scene.file, field,
// ...) if the scene has no such object or it has no area; `field` names where the name came from
// (e.g. "/signs/0/object").
SignSurface signSurfaceFromScene(const Scene& scene, const std::string& object_name,
                                 const std::string& field = "sign.object");
// A planar quad p0..p3 (counter-clockwise from the front), for tests and synthetic signs.
SignSurface signSurfaceFromQuad(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& p3,
                                const std::string& name = "sign");

// Inverse of Camera::generateRay: film position in pixels ((0,0) top-left, y down) of world point
// p, and its depth along the view axis. Returns false if p is not in front of the camera.
bool projectToFilm(const Camera& camera, const Vec3& p, Vec2* film, float* depth = nullptr);

struct MaskParams {
  float sign_erode_px = 0.5f;      // sign pixels: centre at least this far inside the outline
  float gap_px = 1.0f;             // surround starts this far outside the outline
  float annulus_width_px = -1.0f;  // > 0: surround width in pixels; otherwise ...
  float annulus_width_rel = 0.5f;  // ... this times sqrt(projected sign area in pixels)
};

enum class MaskLabel : uint8_t { None = 0, Sign = 1, Surround = 2 };

struct SignMasks {
  int width = 0, height = 0;
  std::vector<uint8_t> label;  // MaskLabel per pixel, row-major like Image
  int sign_pixels = 0, surround_pixels = 0;
  float projected_area_px = 0;  // area of the projected outline in pixels²
  float annulus_width_px = 0;   // the width actually used
  bool in_front = false;        // every vertex of the sign is in front of the camera
  bool cut_by_frame = false;    // part of the sign or its surround falls outside the image
  int occluded_sign_pixels = 0; // removed by applyOcclusion
  MaskLabel at(int x, int y) const { return MaskLabel(label[size_t(y) * width + x]); }
};

// Sign and surround masks for `camera` (its width/height give the image size). If the sign is not
// entirely in front of the camera the masks are empty and in_front is false.
SignMasks signMasks(const Camera& camera, const SignSurface& sign, const MaskParams& params = {});
// (applyOcclusion, which removes obstructed sign pixels by ray casting, is in study/sign_view.h.)

// Camera at `eye` aimed at the sign's centroid, with the vertical field of view chosen so that the
// sign's angular extent fills `sign_fill` of the image (half-width or half-height, whichever binds),
// which leaves room for the surround annulus of MaskParams' default widths. `up` should not be
// parallel to the view direction (a perpendicular is substituted if it is).
Camera observerCamera(const Vec3& eye, const SignSurface& sign, int width, int height, const Vec3& up,
                      float sign_fill = 0.4f);

struct ContrastParams {
  double threshold = 0.05;        // δ_c, Jin's range 0.01–0.05
  double dark_floor_cd = 1e-6;    // L_bg below this is taken as this (keeps C finite in darkness)
  int min_sign_pixels = 4;        // fewer: the sign is not resolved (valid = false)
  int min_surround_pixels = 8;
  double decision_z = 2.0;        // |C| must clear δ_c by this many standard errors either way
  double min_lit_fraction = 0.5;  // each mask: at least this fraction of its pixels > 0 in every
                                  // render, else its mean is too sparse to trust (indeterminate)
};

// The rendered verdict. Only Visible counts as visible.
enum class RenderedDecision : uint8_t { Invalid = 0, Visible, NotVisible, Indeterminate, NoSignal };
// "invalid", "visible", "not_visible", "indeterminate", "no_signal" (the rows' rendered_decision).
const char* decisionName(RenderedDecision d);

// C = (L_t − L_b) / max(L_b, floor).
double weberContrast(double l_target, double l_background, double dark_floor = 1e-6);

struct RenderedContrast {
  double l_sign = 0, l_bg = 0;                // cd/m², means over the masks (all renders pooled)
  double l_sign_stderr = 0, l_bg_stderr = 0;  // Monte Carlo standard errors of those means
  double contrast = 0, contrast_stderr = 0;   // Weber contrast and its Monte Carlo standard error σ_C
  // The two estimates σ_C is the larger of (K >= 2): per-pixel variance across the renders,
  // propagated to first order assuming independent pixels; and the scatter of the K renders' own
  // contrasts (catches errors correlated between pixels, e.g. shared cache records). With K = 1
  // only the first exists and it is the pixel scatter inside each mask (noise plus real structure).
  double contrast_stderr_pixels = 0, contrast_stderr_renders = 0;
  int renders = 1;                            // K, independent renders behind the estimate
  double lit_sign = 0, lit_bg = 0;            // fraction of mask pixels > 0, lowest over the renders
  bool dark_mask = false;                     // a lit fraction below min_lit_fraction (indeterminate)
  double threshold = 0.05, decision_z = 2.0;
  RenderedDecision decision = RenderedDecision::Invalid;
  bool visible = false;  // decision == Visible
  bool valid = false;    // enough sign and surround pixels, finite values
  std::string reason;    // why not valid, indeterminate or no signal (empty when decided on C)
  int sign_pixels = 0, surround_pixels = 0;
  int rejected_pixels = 0;  // non-finite luminance in a mask in any render (left out of every render)
};

// Mean luminance over the masks, contrast, its standard error and the decision, from K >= 1
// independent renders of the same view (luminance per pixel, cd/m², e.g. luminanceMap(image)); the
// pooled luminance is their per-pixel mean, so the renders should have equal spp.
RenderedContrast renderedContrast(const std::vector<std::vector<float>>& renders, const SignMasks& masks,
                                  const ContrastParams& params = {});
// One render (K = 1): σ_C from the pixel scatter only, which over-states the noise where the
// surround has structure and under-states it where few samples found light (the lit fraction rule
// then applies). Prefer the K >= 2 form (renderSignView does).
RenderedContrast renderedContrast(const std::vector<float>& luminance, const SignMasks& masks,
                                  const ContrastParams& params = {});
// Per-pixel mean of K luminance maps of equal size.
std::vector<float> meanLuminance(const std::vector<std::vector<float>>& renders);
// Luminance per pixel, cd/m² (photometric() of each spectral pixel).
std::vector<float> luminanceMap(const Image& image);

}  // namespace smokevis
