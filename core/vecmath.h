#pragma once
// Small fixed-size vector math used everywhere in the engine (pbrt-v4 style, float by default).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace smokevis {

constexpr float kPi = 3.14159265358979323846f;
constexpr float kInvPi = 0.31830988618379067154f;
constexpr float kInv4Pi = 0.07957747154594766788f;
constexpr float kInfinity = std::numeric_limits<float>::infinity();

template <typename T>
struct Vec3T {
  T x = 0, y = 0, z = 0;
  constexpr Vec3T() = default;
  constexpr Vec3T(T x_, T y_, T z_) : x(x_), y(y_), z(z_) {}
  template <typename U>
  constexpr explicit Vec3T(const Vec3T<U>& o) : x(T(o.x)), y(T(o.y)), z(T(o.z)) {}
  constexpr T operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  T& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr Vec3T operator+(const Vec3T& o) const { return {x + o.x, y + o.y, z + o.z}; }
  constexpr Vec3T operator-(const Vec3T& o) const { return {x - o.x, y - o.y, z - o.z}; }
  constexpr Vec3T operator-() const { return {-x, -y, -z}; }
  constexpr Vec3T operator*(T s) const { return {x * s, y * s, z * s}; }
  constexpr Vec3T operator/(T s) const { return {x / s, y / s, z / s}; }
  constexpr Vec3T operator*(const Vec3T& o) const { return {x * o.x, y * o.y, z * o.z}; }
  Vec3T& operator+=(const Vec3T& o) { x += o.x; y += o.y; z += o.z; return *this; }
  Vec3T& operator-=(const Vec3T& o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
  Vec3T& operator*=(T s) { x *= s; y *= s; z *= s; return *this; }
  constexpr bool operator==(const Vec3T& o) const { return x == o.x && y == o.y && z == o.z; }
};
using Vec3 = Vec3T<float>;
using Vec3d = Vec3T<double>;

template <typename T> constexpr Vec3T<T> operator*(T s, const Vec3T<T>& v) { return v * s; }
template <typename T> constexpr T dot(const Vec3T<T>& a, const Vec3T<T>& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <typename T> constexpr Vec3T<T> cross(const Vec3T<T>& a, const Vec3T<T>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <typename T> inline T length(const Vec3T<T>& v) { return std::sqrt(dot(v, v)); }
template <typename T> constexpr T lengthSquared(const Vec3T<T>& v) { return dot(v, v); }
template <typename T> inline Vec3T<T> normalize(const Vec3T<T>& v) { return v / length(v); }
template <typename T> inline T distance(const Vec3T<T>& a, const Vec3T<T>& b) { return length(a - b); }
template <typename T> inline Vec3T<T> vmin(const Vec3T<T>& a, const Vec3T<T>& b) {
  return {std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)};
}
template <typename T> inline Vec3T<T> vmax(const Vec3T<T>& a, const Vec3T<T>& b) {
  return {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)};
}
template <typename T> inline bool isFinite(const Vec3T<T>& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
template <typename T> inline Vec3T<T> faceForward(const Vec3T<T>& n, const Vec3T<T>& v) {
  return dot(n, v) < T(0) ? -n : n;
}

struct Vec2 {
  float x = 0, y = 0;
};

// Orthonormal frame around a unit vector z; Duff et al. 2017, "Building an Orthonormal Basis,
// Revisited" (JCGT 6(1)).
struct Frame {
  Vec3 x{1, 0, 0}, y{0, 1, 0}, z{0, 0, 1};
  static Frame fromZ(const Vec3& n) {
    const float sign = std::copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z);
    const float b = n.x * n.y * a;
    Frame f;
    f.x = {1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x};
    f.y = {b, sign + n.y * n.y * a, -n.y};
    f.z = n;
    return f;
  }
  // Frame with z along `forward`, y as close as possible to `up`.
  static Frame fromZY(const Vec3& forward, const Vec3& up) {
    Frame f;
    f.z = normalize(forward);
    f.x = normalize(cross(up, f.z));
    f.y = cross(f.z, f.x);
    return f;
  }
  Vec3 toLocal(const Vec3& v) const { return {dot(v, x), dot(v, y), dot(v, z)}; }
  Vec3 fromLocal(const Vec3& v) const { return x * v.x + y * v.y + z * v.z; }
};

struct Ray {
  Vec3 o, d;
  float tmax = kInfinity;
  Vec3 at(float t) const { return o + d * t; }
};

struct Bounds3 {
  Vec3 lo{kInfinity, kInfinity, kInfinity}, hi{-kInfinity, -kInfinity, -kInfinity};
  void expand(const Vec3& p) { lo = vmin(lo, p); hi = vmax(hi, p); }
  void expand(const Bounds3& b) { lo = vmin(lo, b.lo); hi = vmax(hi, b.hi); }
  bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
  Vec3 diagonal() const { return hi - lo; }
  Vec3 center() const { return (lo + hi) * 0.5f; }
  bool contains(const Vec3& p) const {
    return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z;
  }
  // Slab test; returns the parametric overlap [t0, t1] of the ray with the box.
  bool intersect(const Ray& r, float* t0, float* t1) const {
    float a = 0, b = r.tmax;
    for (int i = 0; i < 3; ++i) {
      const float inv = 1.0f / r.d[i];
      float tn = (lo[i] - r.o[i]) * inv, tf = (hi[i] - r.o[i]) * inv;
      if (tn > tf) std::swap(tn, tf);
      a = tn > a ? tn : a;
      b = tf < b ? tf : b;
      if (a > b) return false;
    }
    *t0 = a;
    *t1 = b;
    return true;
  }
};

}  // namespace smokevis
