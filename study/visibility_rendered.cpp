#include "study/visibility_rendered.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <tuple>

#include "core/error.h"
#include "core/spectrum.h"

namespace smokevis {

namespace {

void finishSurface(SignSurface& s, const std::string& file, const std::string& field) {
  Vec3 c{0, 0, 0}, n{0, 0, 0};
  float area = 0;
  for (int t = 0; t < s.triangleCount(); ++t) {
    const Vec3& a = s.vertices[3 * t];
    const Vec3& b = s.vertices[3 * t + 1];
    const Vec3& d = s.vertices[3 * t + 2];
    const Vec3 ng = cross(b - a, d - a);
    const float at = 0.5f * length(ng);
    area += at;
    n += ng * 0.5f;
    c += (a + b + d) * (at / 3.0f);
  }
  if (!(area > 0) || !(length(n) > 0))
    throw InputError(file, field, "the sign surface '" + s.object + "' has no area; expected a quad or polygon");
  s.area = area;
  s.centroid = c / area;
  s.normal = normalize(n);
}

struct Edge2 {
  Vec2 a, b;
};

// Distance from q to segment ab.
float segmentDistance(const Vec2& q, const Vec2& a, const Vec2& b) {
  const float ex = b.x - a.x, ey = b.y - a.y;
  const float len2 = ex * ex + ey * ey;
  float t = len2 > 0 ? ((q.x - a.x) * ex + (q.y - a.y) * ey) / len2 : 0.0f;
  t = std::clamp(t, 0.0f, 1.0f);
  const float dx = q.x - (a.x + t * ex), dy = q.y - (a.y + t * ey);
  return std::sqrt(dx * dx + dy * dy);
}

float edgeFunction(const Vec2& a, const Vec2& b, const Vec2& q) {
  return (b.x - a.x) * (q.y - a.y) - (b.y - a.y) * (q.x - a.x);
}

bool insideTriangle(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& q) {
  const float e0 = edgeFunction(a, b, q), e1 = edgeFunction(b, c, q), e2 = edgeFunction(c, a, q);
  return (e0 >= 0 && e1 >= 0 && e2 >= 0) || (e0 <= 0 && e1 <= 0 && e2 <= 0);
}

Frame cameraFrame(const Camera& camera) { return Frame::fromZY(camera.look_at - camera.position, camera.up); }

}  // namespace

SignSurface signSurfaceFromScene(const Scene& scene, const std::string& object_name, const std::string& field) {
  int index = -1;
  for (size_t i = 0; i < scene.object_names.size(); ++i)
    if (scene.object_names[i] == object_name) index = int(i);
  if (index < 0) {
    std::string have;
    for (const auto& n : scene.object_names) have += (have.empty() ? "" : ", ") + n;
    throw InputError(scene.file, field,
                     "no object named '" + object_name + "' in the scene (objects: " + have + ")");
  }
  SignSurface s;
  s.object = object_name;
  s.object_index = uint32_t(index);
  const TriangleMesh& m = scene.mesh;
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    if (m.object[t] != uint32_t(index)) continue;
    for (int k = 0; k < 3; ++k) s.vertices.push_back(m.positions[m.triangles[t].v[k]]);
  }
  finishSurface(s, scene.file, field);
  return s;
}

SignSurface signSurfaceFromQuad(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& p3,
                                const std::string& name) {
  SignSurface s;
  s.object = name;
  s.vertices = {p0, p1, p2, p0, p2, p3};
  finishSurface(s, "", "sign");
  return s;
}

bool projectToFilm(const Camera& camera, const Vec3& p, Vec2* film, float* depth) {
  const Frame f = cameraFrame(camera);
  const Vec3 v = p - camera.position;
  const float dz = dot(v, f.z);
  if (depth) *depth = dz;
  if (!(dz > 1e-6f * length(v))) return false;
  // Camera::generateRay: d ∝ z − x·sx + y·sy.
  const float sx = -dot(v, f.x) / dz, sy = dot(v, f.y) / dz;
  const float t = std::tan(0.5f * camera.vfov_degrees * kPi / 180.0f);
  const float aspect = float(camera.width) / float(camera.height);
  film->x = (sx / (t * aspect) + 1.0f) * 0.5f * float(camera.width);
  film->y = (1.0f - sy / t) * 0.5f * float(camera.height);
  return std::isfinite(film->x) && std::isfinite(film->y);
}

SignMasks signMasks(const Camera& camera, const SignSurface& sign, const MaskParams& params) {
  SignMasks m;
  m.width = camera.width;
  m.height = camera.height;
  m.label.assign(size_t(m.width) * m.height, uint8_t(MaskLabel::None));
  const int nt = sign.triangleCount();
  std::vector<Vec2> proj(sign.vertices.size());
  for (size_t i = 0; i < sign.vertices.size(); ++i)
    if (!projectToFilm(camera, sign.vertices[i], &proj[i])) return m;  // in_front stays false
  m.in_front = true;

  // Outline: triangle edges used once (shared edges of a tessellated polygon are interior).
  using Key = std::tuple<float, float, float, float, float, float>;
  std::map<Key, std::pair<int, Edge2>> edges;
  auto key = [](const Vec3& a, const Vec3& b) {
    const bool swap = std::tie(a.x, a.y, a.z) > std::tie(b.x, b.y, b.z);
    const Vec3& p = swap ? b : a;
    const Vec3& q = swap ? a : b;
    return Key{p.x, p.y, p.z, q.x, q.y, q.z};
  };
  float area = 0;
  float lo_x = kInfinity, lo_y = kInfinity, hi_x = -kInfinity, hi_y = -kInfinity;
  for (int t = 0; t < nt; ++t) {
    const Vec2 &a = proj[3 * t], &b = proj[3 * t + 1], &c = proj[3 * t + 2];
    area += 0.5f * std::fabs(edgeFunction(a, b, c));
    for (int k = 0; k < 3; ++k) {
      const int i = 3 * t + k, j = 3 * t + (k + 1) % 3;
      auto& e = edges[key(sign.vertices[i], sign.vertices[j])];
      e.first++;
      e.second = Edge2{proj[i], proj[j]};
      lo_x = std::min(lo_x, proj[i].x);
      hi_x = std::max(hi_x, proj[i].x);
      lo_y = std::min(lo_y, proj[i].y);
      hi_y = std::max(hi_y, proj[i].y);
    }
  }
  std::vector<Edge2> outline;
  for (const auto& [k, e] : edges)
    if (e.first == 1) outline.push_back(e.second);
  m.projected_area_px = area;
  m.annulus_width_px = params.annulus_width_px > 0 ? params.annulus_width_px
                                                   : params.annulus_width_rel * std::sqrt(area);
  const float outer = params.gap_px + m.annulus_width_px;

  const float bx0 = lo_x - outer, bx1 = hi_x + outer, by0 = lo_y - outer, by1 = hi_y + outer;
  m.cut_by_frame = bx0 < 0 || by0 < 0 || bx1 > float(m.width) || by1 > float(m.height);
  const int x0 = std::max(0, int(std::floor(bx0))), x1 = std::min(m.width - 1, int(std::ceil(bx1)));
  const int y0 = std::max(0, int(std::floor(by0))), y1 = std::min(m.height - 1, int(std::ceil(by1)));
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const Vec2 q{float(x) + 0.5f, float(y) + 0.5f};
      bool inside = false;
      for (int t = 0; t < nt && !inside; ++t) inside = insideTriangle(proj[3 * t], proj[3 * t + 1], proj[3 * t + 2], q);
      float d = kInfinity;
      for (const Edge2& e : outline) d = std::min(d, segmentDistance(q, e.a, e.b));
      uint8_t& l = m.label[size_t(y) * m.width + x];
      if (inside && d >= params.sign_erode_px) {
        l = uint8_t(MaskLabel::Sign);
        ++m.sign_pixels;
      } else if (!inside && d >= params.gap_px && d <= outer) {
        l = uint8_t(MaskLabel::Surround);
        ++m.surround_pixels;
      }
    }
  return m;
}

Camera observerCamera(const Vec3& eye, const SignSurface& sign, int width, int height, const Vec3& up_in,
                      float sign_fill) {
  Camera cam;
  cam.position = eye;
  cam.look_at = sign.centroid;
  cam.width = width;
  cam.height = height;
  const Vec3 fwd = normalize(sign.centroid - eye);
  Vec3 up = up_in;
  if (!(length(cross(up, fwd)) > 1e-3f * length(up))) {
    // Looking along `up`: take any perpendicular.
    up = std::fabs(fwd.x) < 0.9f ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  }
  cam.up = up;
  const Frame f = Frame::fromZY(fwd, up);
  float tx = 0, ty = 0;
  for (const Vec3& p : sign.vertices) {
    const Vec3 v = p - eye;
    const float dz = std::max(dot(v, f.z), 1e-6f * length(v));
    tx = std::max(tx, std::fabs(dot(v, f.x)) / dz);
    ty = std::max(ty, std::fabs(dot(v, f.y)) / dz);
  }
  const float aspect = float(width) / float(height);
  const float t = std::max(ty, tx / aspect) / std::clamp(sign_fill, 0.01f, 1.0f);
  cam.vfov_degrees = std::clamp(2.0f * std::atan(t) * 180.0f / kPi, 0.05f, 170.0f);
  return cam;
}

double weberContrast(double l_target, double l_background, double dark_floor) {
  return (l_target - l_background) / std::max(l_background, dark_floor);
}

const char* decisionName(RenderedDecision d) {
  switch (d) {
    case RenderedDecision::Visible: return "visible";
    case RenderedDecision::NotVisible: return "not_visible";
    case RenderedDecision::Indeterminate: return "indeterminate";
    case RenderedDecision::NoSignal: return "no_signal";
    case RenderedDecision::Invalid: break;
  }
  return "invalid";
}

std::vector<float> meanLuminance(const std::vector<std::vector<float>>& renders) {
  if (renders.empty()) return {};
  std::vector<double> acc(renders[0].size(), 0.0);
  for (const auto& r : renders)
    for (size_t i = 0; i < acc.size() && i < r.size(); ++i) acc[i] += r[i];
  std::vector<float> out(acc.size());
  for (size_t i = 0; i < acc.size(); ++i) out[i] = float(acc[i] / double(renders.size()));
  return out;
}

RenderedContrast renderedContrast(const std::vector<float>& luminance, const SignMasks& masks,
                                  const ContrastParams& params) {
  return renderedContrast(std::vector<std::vector<float>>{luminance}, masks, params);
}

// Estimators (K renders, n pixels of a mask, v_ik the luminance of pixel i in render k):
//   L = (1/n) Σ_i v̄_i with v̄_i = (1/K) Σ_k v_ik                        (pooled mean)
//   σ²_pix(L) = (1/n²) Σ_i s_i² / K,  s_i² = Σ_k (v_ik − v̄_i)² / (K − 1)   (independent pixels)
//   σ²_ren(L) = Σ_k (M_k − L)² / (K (K − 1)),  M_k = (1/n) Σ_i v_ik        (independent renders)
// and for C = L_s / L_b − 1: σ_C,pix by first-order propagation of σ_pix (sign and surround
// independent), σ_C,ren = sd of the K renders' own contrasts C_k / √K; σ_C = max of the two, so the
// estimate neither misses pixel-correlated error nor rests on K − 1 degrees of freedom alone.
RenderedContrast renderedContrast(const std::vector<std::vector<float>>& renders, const SignMasks& masks,
                                  const ContrastParams& params) {
  RenderedContrast r;
  r.threshold = params.threshold;
  r.decision_z = params.decision_z;
  const int K = int(renders.size());
  r.renders = std::max(K, 1);
  if (!masks.in_front) {
    r.reason = "sign behind the observer";
    return r;
  }
  if (K == 0) throw InputError("", "image", "no rendered luminance map");
  for (const auto& lum : renders)
    if (lum.size() != masks.label.size())
      throw InputError("", "image", "luminance map has " + std::to_string(lum.size()) +
                                        " pixels, the sign masks " + std::to_string(masks.label.size()));
  double s[3] = {0, 0, 0}, s2[3] = {0, 0, 0}, pixvar[3] = {0, 0, 0};
  int n[3] = {0, 0, 0};
  std::vector<double> sum_k[3], lit_k[3];
  for (int l = 1; l < 3; ++l) sum_k[l].assign(size_t(K), 0.0), lit_k[l].assign(size_t(K), 0.0);
  for (size_t i = 0; i < masks.label.size(); ++i) {
    const int l = masks.label[i];
    if (l == 0) continue;
    bool finite = true;
    double m = 0;
    for (int k = 0; k < K; ++k) {
      const double v = renders[size_t(k)][i];
      finite = finite && std::isfinite(v);
      m += v;
    }
    if (!finite) {
      ++r.rejected_pixels;
      continue;
    }
    m /= K;
    double dev2 = 0;
    for (int k = 0; k < K; ++k) {
      const double v = renders[size_t(k)][i];
      sum_k[l][size_t(k)] += v;
      lit_k[l][size_t(k)] += v > 0 ? 1.0 : 0.0;
      dev2 += (v - m) * (v - m);
    }
    if (K > 1) pixvar[l] += dev2 / (K - 1);
    s[l] += m;
    s2[l] += m * m;
    ++n[l];
  }
  r.sign_pixels = n[1];
  r.surround_pixels = n[2];
  auto mean = [&](int l) { return n[l] ? s[l] / n[l] : 0.0; };
  // Variance of the pooled mean of mask l from the pixels: across the renders (K > 1) or, for one
  // render, the scatter of the mask's pixels.
  auto varPixels = [&](int l) {
    if (K > 1) return n[l] ? pixvar[l] / (double(K) * n[l] * n[l]) : 0.0;
    if (n[l] < 2) return 0.0;
    const double m = s[l] / n[l];
    return std::max(0.0, (s2[l] - n[l] * m * m) / (n[l] - 1)) / n[l];
  };
  auto varRenders = [&](int l) {
    if (K < 2 || !n[l]) return 0.0;
    const double m = mean(l);
    double v = 0;
    for (int k = 0; k < K; ++k) v += (sum_k[l][size_t(k)] / n[l] - m) * (sum_k[l][size_t(k)] / n[l] - m);
    return v / (double(K) * (K - 1));
  };
  r.l_sign = mean(1);
  r.l_bg = mean(2);
  r.l_sign_stderr = std::sqrt(std::max(varPixels(1), varRenders(1)));
  r.l_bg_stderr = std::sqrt(std::max(varPixels(2), varRenders(2)));
  if (n[1] < params.min_sign_pixels) {
    r.reason = "sign not resolved (" + std::to_string(n[1]) + " pixels)";
    return r;
  }
  if (n[2] < params.min_surround_pixels) {
    r.reason = "surround not resolved (" + std::to_string(n[2]) + " pixels)";
    return r;
  }
  const double dark = params.dark_floor_cd;
  const double lb = std::max(r.l_bg, dark);
  r.contrast = weberContrast(r.l_sign, r.l_bg, dark);
  // First-order propagation for C = L_t / L_b − 1.
  const double vs = varPixels(1), vb = varPixels(2);
  r.contrast_stderr_pixels = std::sqrt(vs + (r.l_sign / lb) * (r.l_sign / lb) * vb) / lb;
  if (K > 1) {
    std::vector<double> ck(static_cast<size_t>(K), 0.0);
    double cm = 0;
    for (int k = 0; k < K; ++k) {
      ck[size_t(k)] = weberContrast(sum_k[1][size_t(k)] / n[1], sum_k[2][size_t(k)] / n[2], dark);
      cm += ck[size_t(k)] / K;
    }
    double v = 0;
    for (double c : ck) v += (c - cm) * (c - cm);
    r.contrast_stderr_renders = std::sqrt(v / (double(K) * (K - 1)));
  }
  r.contrast_stderr = std::max(r.contrast_stderr_pixels, r.contrast_stderr_renders);
  r.valid = std::isfinite(r.contrast) && std::isfinite(r.contrast_stderr);
  if (!r.valid) {
    r.reason = "non-finite contrast";
    r.contrast = 0;
    r.contrast_stderr = r.contrast_stderr_pixels = r.contrast_stderr_renders = 0;
    return r;
  }
  r.lit_sign = r.lit_bg = 1.0;
  for (int k = 0; k < K; ++k) {
    r.lit_sign = std::min(r.lit_sign, lit_k[1][size_t(k)] / n[1]);
    r.lit_bg = std::min(r.lit_bg, lit_k[2][size_t(k)] / n[2]);
  }
  auto pct = [](double f) { return std::to_string(int(std::lround(100 * f))) + " %"; };
  if (r.l_sign <= dark && r.l_bg <= dark) {
    r.decision = RenderedDecision::NoSignal;
    r.reason = "no signal: sign and surround both darker than the floor";
  } else if (r.lit_sign < params.min_lit_fraction || r.lit_bg < params.min_lit_fraction) {
    r.decision = RenderedDecision::Indeterminate;
    r.dark_mask = true;
    const bool sign_dark = r.lit_sign < params.min_lit_fraction;
    r.reason = std::string("indeterminate: ") + (sign_dark ? "sign" : "surround") + " mostly dark (" +
               pct(sign_dark ? r.lit_sign : r.lit_bg) + " of its pixels received light); raise spp";
  } else {
    const double c = std::fabs(r.contrast), m = params.decision_z * r.contrast_stderr;
    if (c - m >= params.threshold) {
      r.decision = RenderedDecision::Visible;
    } else if (c + m < params.threshold) {
      r.decision = RenderedDecision::NotVisible;
    } else {
      r.decision = RenderedDecision::Indeterminate;
      char buf[160];
      std::snprintf(buf, sizeof buf, "indeterminate: |C| = %.3g within %.3g standard errors (%.2g) of the threshold",
                    c, params.decision_z, r.contrast_stderr);
      r.reason = buf;
    }
  }
  r.visible = r.decision == RenderedDecision::Visible;
  return r;
}

std::vector<float> luminanceMap(const Image& image) {
  std::vector<float> y(image.pixels.size());
  for (size_t i = 0; i < y.size(); ++i) y[i] = float(photometric(image.pixels[i]));
  return y;
}

}  // namespace smokevis
