#include "core/geometry.h"

#include <embree3/rtcore.h>

#include <cstring>
#include <stdexcept>
#include <string>

namespace smokevis {

namespace {
inline int32_t floatAsInt(float f) { int32_t i; std::memcpy(&i, &f, 4); return i; }
inline float intAsFloat(int32_t i) { float f; std::memcpy(&f, &i, 4); return f; }

// Waechter & Binder 2019 (Ray Tracing Gems ch. 6), constants as in the chapter / Falcor.
constexpr float kOrigin = 1.0f / 32.0f;
constexpr float kFloatScale = 1.0f / 65536.0f;
constexpr float kIntScale = 256.0f;

inline float offsetComponent(float p, float n) {
  const int32_t of = int32_t(kIntScale * n);
  const float pi = intAsFloat(floatAsInt(p) + (p < 0 ? -of : of));
  return std::fabs(p) < kOrigin ? p + kFloatScale * n : pi;
}

void embreeError(void*, RTCError code, const char* str) {
  // Errors at build time are turned into exceptions by the constructor's rtcGetDeviceError check.
  (void)code;
  (void)str;
}
}  // namespace

Vec3 offsetRayOrigin(const Vec3& p, const Vec3& n) {
  return {offsetComponent(p.x, n.x), offsetComponent(p.y, n.y), offsetComponent(p.z, n.z)};
}

RayTracer::RayTracer(const Scene& scene) : scene_(scene) {
  RTCDevice dev = rtcNewDevice(nullptr);
  if (!dev) throw std::runtime_error("Embree: rtcNewDevice failed (error " + std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
  rtcSetDeviceErrorFunction(dev, embreeError, nullptr);
  device_ = dev;
  RTCScene sc = rtcNewScene(dev);
  rtc_scene_ = sc;
  rtcSetSceneBuildQuality(sc, RTC_BUILD_QUALITY_HIGH);
  rtcSetSceneFlags(sc, RTC_SCENE_FLAG_ROBUST);

  const TriangleMesh& m = scene.mesh;
  if (!m.triangles.empty()) {
    RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetGeometryBuildQuality(g, RTC_BUILD_QUALITY_HIGH);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), m.positions.size()));
    for (size_t i = 0; i < m.positions.size(); ++i) {
      vb[3 * i + 0] = m.positions[i].x;
      vb[3 * i + 1] = m.positions[i].y;
      vb[3 * i + 2] = m.positions[i].z;
    }
    auto* ib = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(uint32_t), m.triangles.size()));
    for (size_t i = 0; i < m.triangles.size(); ++i)
      for (int k = 0; k < 3; ++k) ib[3 * i + k] = m.triangles[i].v[k];
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(sc, g, 0);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(sc);
  const RTCError err = rtcGetDeviceError(dev);
  if (err != RTC_ERROR_NONE) {
    rtcReleaseScene(sc);
    rtcReleaseDevice(dev);
    throw std::runtime_error("Embree: scene build failed (error " + std::to_string(int(err)) + ")");
  }
  unit_normals_.resize(m.triangles.size());
  for (size_t i = 0; i < m.triangles.size(); ++i) {
    const Triangle& t = m.triangles[i];
    const Vec3& p0 = m.positions[t.v[0]];
    const Vec3 n = cross(m.positions[t.v[1]] - p0, m.positions[t.v[2]] - p0);
    const float len = length(n);
    unit_normals_[i] = len > 0 ? n / len : Vec3{0, 0, 1};
  }
  const Bounds3 b = scene.bounds();
  if (!b.empty()) {
    center_ = b.center();
    radius_ = 0.5f * length(b.diagonal());
  }
}

RayTracer::~RayTracer() {
  if (rtc_scene_) rtcReleaseScene(static_cast<RTCScene>(rtc_scene_));
  if (device_) rtcReleaseDevice(static_cast<RTCDevice>(device_));
}

bool RayTracer::intersect(const Ray& ray, SurfaceHit* hit) const {
  if (recorder_) recorder_->push_back({ray, false});
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  rh.ray.org_x = ray.o.x; rh.ray.org_y = ray.o.y; rh.ray.org_z = ray.o.z;
  rh.ray.dir_x = ray.d.x; rh.ray.dir_y = ray.d.y; rh.ray.dir_z = ray.d.z;
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = ray.tmax;
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(static_cast<RTCScene>(rtc_scene_), &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  const TriangleMesh& m = scene_.mesh;
  const uint32_t tri = rh.hit.primID;
  const Triangle& t = m.triangles[tri];
  const Vec3& p0 = m.positions[t.v[0]];
  const Vec3& p1 = m.positions[t.v[1]];
  const Vec3& p2 = m.positions[t.v[2]];
  const float u = rh.hit.u, v = rh.hit.v, w = 1.0f - u - v;
  hit->t = rh.ray.tfar;
  hit->p = p0 * w + p1 * u + p2 * v;
  hit->ng = unit_normals_[tri];
  hit->tri = tri;
  hit->material = m.material[tri];
  hit->light = m.light[tri];
  hit->u = u;
  hit->v = v;
  return true;
}

bool RayTracer::occluded(const Ray& ray) const {
  if (recorder_) recorder_->push_back({ray, true});
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay r;
  r.org_x = ray.o.x; r.org_y = ray.o.y; r.org_z = ray.o.z;
  r.dir_x = ray.d.x; r.dir_y = ray.d.y; r.dir_z = ray.d.z;
  r.tnear = 0.0f;
  r.tfar = ray.tmax;
  r.time = 0.0f;
  r.mask = 0xFFFFFFFFu;
  r.id = 0;
  r.flags = 0;
  rtcOccluded1(static_cast<RTCScene>(rtc_scene_), &ctx, &r);
  return r.tfar < 0.0f;  // Embree sets tfar = -inf on a hit
}

bool RayTracer::visible(const Vec3& from, const Vec3& to) const {
  return !occluded(Ray{from, to - from, 1.0f});
}

}  // namespace smokevis
