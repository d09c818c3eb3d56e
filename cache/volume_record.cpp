#include "cache/volume_record.h"

#include "cache/taylor_fit.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace smokevis {

namespace {

struct Tables {
  Vec3 axis[kVolumeAxes];
  int corners[kVolumeTriangles][3];
  float inv[kVolumeTriangles][9];       // A^-1, row-major, A = [a1 a2 a3] (columns)
  Vec3 side_n[kVolumeTriangles][3];     // normals of the planes (R, a_i, a_j), positive inside
};

int faceAxis(int dim, float s) { return 2 * dim + (s < 0 ? 1 : 0); }
// Edge axis for the pair of dimensions (d1 < d2) with signs s1, s2.
int edgeAxis(int d1, int d2, float s1, float s2) {
  const int pair = (d1 == 0 && d2 == 1) ? 0 : (d1 == 0 && d2 == 2) ? 1 : 2;
  return 6 + 4 * pair + (s1 < 0 ? 2 : 0) + (s2 < 0 ? 1 : 0);
}

Tables buildTables() {
  Tables T;
  const float h = 1.0f / std::sqrt(2.0f);
  for (int d = 0; d < 3; ++d)
    for (int s = 0; s < 2; ++s) {
      Vec3 a;
      a[d] = s ? -1.0f : 1.0f;
      T.axis[2 * d + s] = a;
    }
  const int pairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  for (int pr = 0; pr < 3; ++pr)
    for (int s1 = 0; s1 < 2; ++s1)
      for (int s2 = 0; s2 < 2; ++s2) {
        Vec3 a;
        a[pairs[pr][0]] = s1 ? -h : h;
        a[pairs[pr][1]] = s2 ? -h : h;
        T.axis[6 + 4 * pr + 2 * s1 + s2] = a;
      }
  for (int oct = 0; oct < 8; ++oct) {
    const float sx = (oct & 1) ? -1.0f : 1.0f, sy = (oct & 2) ? -1.0f : 1.0f, sz = (oct & 4) ? -1.0f : 1.0f;
    const int X = faceAxis(0, sx), Y = faceAxis(1, sy), Z = faceAxis(2, sz);
    const int XY = edgeAxis(0, 1, sx, sy), XZ = edgeAxis(0, 2, sx, sz), YZ = edgeAxis(1, 2, sy, sz);
    const int sub[4][3] = {{X, XY, XZ}, {Y, YZ, XY}, {Z, XZ, YZ}, {XY, YZ, XZ}};
    for (int s = 0; s < 4; ++s) {
      const int t = oct * 4 + s;
      for (int c = 0; c < 3; ++c) T.corners[t][c] = sub[s][c];
      const Vec3 a = T.axis[sub[s][0]], b = T.axis[sub[s][1]], c = T.axis[sub[s][2]];
      // Inverse of the matrix with columns a, b, c: rows (b x c, c x a, a x b) / det.
      const Vec3 r0 = cross(b, c), r1 = cross(c, a), r2 = cross(a, b);
      const float det = dot(a, r0);
      const Vec3 rows[3] = {r0 / det, r1 / det, r2 / det};
      for (int i = 0; i < 3; ++i) {
        T.inv[t][3 * i + 0] = rows[i].x;
        T.inv[t][3 * i + 1] = rows[i].y;
        T.inv[t][3 * i + 2] = rows[i].z;
      }
      // Side planes through R containing (a_i, a_j), oriented towards the third corner.
      const Vec3 cs[3] = {a, b, c};
      for (int e = 0; e < 3; ++e) {
        const Vec3& ai = cs[e];
        const Vec3& aj = cs[(e + 1) % 3];
        const Vec3& ak = cs[(e + 2) % 3];
        Vec3 n = cross(ai, aj);
        if (dot(n, ak) < 0) n = -n;
        T.side_n[t][e] = n;
      }
    }
  }
  return T;
}

const Tables& tables() {
  static const Tables T = buildTables();
  return T;
}

}  // namespace

const Vec3& volumeAxis(int k) { return tables().axis[k]; }
const int* volumeTriangleCorners(int t) { return tables().corners[t]; }

int volumeTriangleOf(const Vec3& u) {
  const int oct = (u.x < 0 ? 1 : 0) | (u.y < 0 ? 2 : 0) | (u.z < 0 ? 4 : 0);
  const float ax = std::fabs(u.x), ay = std::fabs(u.y), az = std::fabs(u.z);
  int sub = 3;
  if (ax > ay + az)
    sub = 0;
  else if (ay > ax + az)
    sub = 1;
  else if (az > ax + ay)
    sub = 2;
  return oct * 4 + sub;
}

void volumeTriangleCoords(int t, const Vec3& u, float c[3]) {
  const float* m = tables().inv[t];
  for (int i = 0; i < 3; ++i) c[i] = m[3 * i] * u.x + m[3 * i + 1] * u.y + m[3 * i + 2] * u.z;
}

// The zone coordinates of direction d (any length > 0) shared by the zone location and the render's
// lookup: the triangle, its corner axes k, c_i = (A^-1 d)_i / len_{k_i} and barycentrics b = c / sum c;
// returns sum c (1 / |RP'| for a unit d, |RP| / |RP'| for d = P - x_R).
static float zoneCoords(const float len[kVolumeAxes], const Vec3& d, int* tri, int k[3], float b[3]) {
  *tri = volumeTriangleOf(d);
  const int* corners = volumeTriangleCorners(*tri);
  float c[3];
  volumeTriangleCoords(*tri, d, c);
  float s = 0;
  for (int i = 0; i < 3; ++i) {
    k[i] = corners[i];
    c[i] = std::max(c[i], 0.0f) / len[k[i]];  // rounding can give -1e-8 on an edge
    s += c[i];
  }
  for (int i = 0; i < 3; ++i) b[i] = c[i] / s;
  return s;
}

VolumeZoneLocation locateInVolumeZone(const float len[kVolumeAxes], const Vec3& d) {
  VolumeZoneLocation loc;
  const float r = length(d);
  loc.rp = r;
  loc.rpp = 1.0f / zoneCoords(len, r > 0 ? d / r : Vec3(1, 0, 0), &loc.tri, loc.k, loc.b);
  return loc;
}

float VolumeRecord::maxLength() const {
  float m = 0;
  for (float l : len) m = std::max(m, l);
  return m;
}

Bounds3 VolumeRecord::bounds() const {
  Bounds3 b;
  b.expand(p);
  if (spherical) {
    const Vec3 r(len[0], len[0], len[0]);
    b.expand(p - r);
    b.expand(p + r);
    return b;
  }
  for (int k = 0; k < kVolumeAxes; ++k) b.expand(p + volumeAxis(k) * len[k]);
  return b;
}

bool VolumeRecord::isFinite() const {
  if (!smokevis::isFinite(p) || !phi.isFinite() || !std::isfinite(phi_stderr_rel)) return false;
  for (int k = 0; k < kVolumeAxes; ++k)
    if (!(len[k] > 0) || !std::isfinite(len[k]) || !G1[k].isFinite() || !G2[k].isFinite()) return false;
  return true;
}

VolumeZoneLocation locate(const VolumeRecord& R, const Vec3& P) {
  VolumeZoneLocation loc = locateInVolumeZone(R.len, P - R.p);
  if (R.spherical) loc.rpp = R.len[0];
  return loc;
}

Spectrum volumeExtrapolate(const VolumeRecord& R, const Vec3& P) {
  const VolumeZoneFraction f = zoneFraction(R, P - R.p);
  return volumeModelAt(R, f, f.m);
}

VolumeZoneFraction zoneFraction(const VolumeRecord& R, const Vec3& d) {
  // Signs and |.| comparisons pick the same triangle for d as for d / |d|, so d is used as it is.
  VolumeZoneFraction f;
  const bool centre = d.x == 0 && d.y == 0 && d.z == 0;  // x_R itself: s = 0, the +x triangle
  int tri;
  const float s = zoneCoords(R.len, centre ? Vec3(1, 0, 0) : d, &tri, f.k, f.b);
  f.s = centre ? 0.0f : R.spherical ? length(d) / R.len[0] : s;
  // Spherical records (the baseline) keep the common D = |RP| (m = |RP| / radius): in the haze
  // room it gives them a lower error than the linear-exact blend (docs/method.md).
  f.m = centre ? 0.0f : R.spherical ? f.s : s;
  return f;
}

Spectrum volumeModelAt(const VolumeRecord& R, const VolumeZoneFraction& f, float m) {
  Spectrum v(0.0f);
  for (int i = 0; i < 3; ++i) {
    const int k = f.k[i];
    const float b = f.b[i], D = m * R.len[k], h = 0.5f * D * D;
    for (int w = 0; w < kSpectrumBands; ++w) v.v[w] += b * (R.phi.v[w] + R.G1[k].v[w] * D + R.G2[k].v[w] * h);
  }
  return clampZero(v);
}

bool volumeContribution(const VolumeRecord& R, const Vec3& P, float* weight, Spectrum* weighted_value) {
  // w = |RP'|/|RP| - 1 = 1/s - 1 (capped), from the zone fraction: no |RP| unless P is inside.
  const Vec3 d = P - R.p;
  const VolumeZoneFraction f = zoneFraction(R, d);
  if (!(f.s < 1.0f)) return false;
  const float w = (f.s * kVolumeMaxWeight <= 1.0f ? kVolumeMaxWeight : 1.0f / f.s - 1.0f) * R.fade;
  if (!(w > 0)) return false;
  *weight = w;
  *weighted_value = volumeModelAt(R, f, f.m) * w;
  return true;
}

int zoneIntervals(const VolumeRecord& R, const Ray& ray, float tmin, float tmax, float* t0, float* t1,
                  int max_out) {
  if (max_out <= 0 || !(tmax > tmin)) return 0;
  const Vec3 o = ray.o - R.p;
  const Vec3& d = ray.d;
  if (R.spherical) {
    // |o + t d|^2 = r^2
    const float a = dot(d, d), b = dot(o, d), c = dot(o, o) - R.len[0] * R.len[0];
    const float disc = b * b - a * c;
    if (disc <= 0 || a <= 0) return 0;
    const float q = std::sqrt(disc);
    const float lo = std::max((-b - q) / a, tmin), hi = std::min((-b + q) / a, tmax);
    if (hi <= lo) return 0;
    t0[0] = lo;
    t1[0] = hi;
    return 1;
  }
  const Tables& T = tables();
  std::array<std::pair<float, float>, kVolumeTriangles> iv;
  int n = 0;
  for (int t = 0; t < kVolumeTriangles; ++t) {
    float lo = tmin, hi = tmax;
    bool empty = false;
    auto clip = [&](const Vec3& nrm, float offset) {
      // keep t with dot(nrm, o + t d) - offset >= 0
      const float a = dot(nrm, o) - offset, b = dot(nrm, d);
      if (b == 0.0f) {
        if (a < 0) empty = true;
        return;
      }
      const float tc = -a / b;
      if (b > 0)
        lo = std::max(lo, tc);
      else
        hi = std::min(hi, tc);
      if (hi <= lo) empty = true;
    };
    for (int e = 0; e < 3 && !empty; ++e) clip(T.side_n[t][e], 0.0f);
    if (empty) continue;
    const int* k = T.corners[t];
    const Vec3 E0 = T.axis[k[0]] * R.len[k[0]], E1 = T.axis[k[1]] * R.len[k[1]], E2 = T.axis[k[2]] * R.len[k[2]];
    Vec3 nb = cross(E1 - E0, E2 - E0);
    // R (the origin here) is on the inside: dot(nb, 0 - E0) > 0  <=>  keep dot(-nb, x) >= dot(-nb, E0)
    if (dot(nb, E0) > 0) nb = -nb;
    clip(nb, dot(nb, E0));
    if (empty) continue;
    iv[n++] = {lo, hi};
  }
  if (n == 0) return 0;
  std::sort(iv.begin(), iv.begin() + n);
  const float eps = 1e-5f * (R.maxLength() + std::fabs(tmax - tmin) * 1e-3f);
  int m = 0;
  float cl = iv[0].first, ch = iv[0].second;
  for (int i = 1; i < n; ++i) {
    if (iv[i].first <= ch + eps) {
      ch = std::max(ch, iv[i].second);
      continue;
    }
    if (m < max_out - 1) {
      t0[m] = cl;
      t1[m] = ch;
      ++m;
      cl = iv[i].first;
    }
    ch = std::max(ch, iv[i].second);
  }
  t0[m] = cl;
  t1[m] = ch;
  return m + 1;
}

void fitSecondOrder(const Spectrum& phi0, const float* D, const Spectrum* F, int m, Spectrum* G1, Spectrum* G2) {
  // Rows (D, D^2/2) against F - phi0, weights 1/Y(F)^2 normalised by Y(phi0)^2 (relative error).
  float w[32];
  const double y0 = std::fabs(photometric(phi0));
  for (int j = 0; j < m; ++j) {
    const double y = std::max(std::fabs(photometric(F[j])), 1e-3 * y0 + 1e-30);
    w[j] = float(y0 > 0 ? (y0 * y0) / (y * y) : 1.0);
  }
  fitTaylor(phi0, D, F, w, m, G1, G2);  // the shared weighted least-squares fit (cache/taylor_fit.h)
}

}  // namespace smokevis
