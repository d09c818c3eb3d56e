#pragma once
// Classic (Jin / FDSVisMap) visibility of exit signs along escape routes, METHOD.md §5.
//
// For a sign s, an observer point p and a time t:
//   K̄ = (1/L) ∫_0^L K(p + l·u, t) dl          path-averaged extinction along the line of sight
//                                              (u = unit vector p → s, L = |s − p|), midpoint rule
//                                              with steps of at most `step` metres;
//   V = min(C / K̄, V_max)                      Jin's visibility, C = 8 light-emitting, 3
//                                              light-reflecting, V_max = 30 m (FDS MAXIMUM_VISIBILITY);
//   visible  iff  V ≥ L, the sign faces the observer within its viewing half-angle, and the line
//   of sight is not obstructed by scene geometry.
// Börger, Belt, Arnold, "A waypoint based approach to visibility in performance based fire safety
// design", Fire Safety Journal 150 (2024) 104269 (FDSVisMap); Jin, SFPE Handbook, "Visibility and
// human behavior in fire smoke". literature.md §3.1–3.2.
//
// ASET of a route point: the first evaluated time at which it sees none of the signs (FDSVisMap's
// ASET map); route ASET: the earliest ASET over its points (the first time some point of the route
// has lost sight of every sign).
#include <algorithm>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/geometry.h"
#include "core/vecmath.h"
#include "study/visibility_rows.h"

namespace smokevis {

enum class SignType { Emitting, Reflecting };
const char* signTypeName(SignType t);

struct Sign {
  std::string id;
  SignType type = SignType::Emitting;
  Vec3 position;            // centre of the sign face, world metres
  bool omni = false;        // visible from every direction (no normal)
  Vec3 normal{1, 0, 0};     // unit normal of the face, towards its viewers (ignored if omni)
  float half_angle_deg = 90.0f;  // viewing half-angle about the normal: seen iff angle < half-angle
  float c = 0;              // Jin's constant; 0 = by type (8 emitting, 3 reflecting)
  std::string object;       // optional: the scene object holding its surface (rendered metric)

  float cFactor() const { return c > 0 ? c : (type == SignType::Emitting ? 8.0f : 3.0f); }
  // Within the viewing angle from observer `eye`.
  bool facing(const Vec3& eye) const;
};

inline constexpr int kMaxRoutePoints = 100000;  // observer points a route's spacing may give

struct Route {
  std::string id;
  std::vector<Vec3> polyline;  // observer eye positions (at eye height), world metres
  float spacing = 0.5f;        // resampling step along the polyline, m (<= 0: the vertices only)
  // Points every `spacing` metres of arc length from the first vertex, plus the last vertex.
  std::vector<Vec3> points() const;
};

struct ClassicParams {
  float v_max = 30.0f;  // m, FDS MAXIMUM_VISIBILITY
  float step = 0.05f;   // m, integration step along the line of sight (at most)
};

// Extinction coefficient K(p, t) in 1/m.
using ExtinctionFn = std::function<float(const Vec3& p, double t)>;
// true if the segment from → to is free of geometry. Null = nothing obstructs.
using LineOfSightFn = std::function<bool(const Vec3& from, const Vec3& to)>;

// Line of sight through the scene's geometry with Embree. The sign end is pulled back towards the
// observer by max(1 mm, 1e-4·L) so the sign's own surface (or the wall it hangs on) does not count.
inline LineOfSightFn lineOfSight(const RayTracer& tracer) {
  return [&tracer](const Vec3& from, const Vec3& to) {
    const Vec3 d = to - from;
    const float L = length(d);
    if (L <= 0) return true;
    const float back = std::max(1e-3f, 1e-4f * L);
    return L <= back || tracer.visible(from, from + d * ((L - back) / L));
  };
}

// K̄ along a → b (midpoint rule, n = ceil(|b − a| / step) steps, at most kMaxSightSamples); K(a)
// if a == b.
inline constexpr int kMaxSightSamples = 1000000;  // 50 km at the default 0.05 m step
template <typename F>
double pathAveragedExtinction(const F& K, const Vec3& a, const Vec3& b, float step) {
  const double L = double(length(b - a));
  if (!(L > 0)) return double(K(a));
  const int n = int(std::clamp(std::ceil(L / double(step)), 1.0, double(kMaxSightSamples)));
  double sum = 0;
  for (int i = 0; i < n; ++i) sum += double(K(a + (b - a) * float((i + 0.5) / n)));
  return sum / n;
}

// Jin's visibility V = min(C / K̄, V_max) (V_max for K̄ <= 0).
inline double jinVisibilityDistance(double k_mean, double c, double v_max) {
  return k_mean > 0 ? std::min(c / k_mean, v_max) : v_max;
}

struct ClassicRow {
  double time_s = 0;
  std::string route;
  int point = 0;
  Vec3 position;          // observer eye
  std::string sign;
  std::string sign_type;  // "emitting" | "reflecting"
  double distance_m = 0;  // eye → sign centre
  double k_mean = 0;      // K̄, 1/m
  double c_factor = 0;    // C
  double visibility_m = 0;  // min(C/K̄, V_max)
  bool in_view_angle = true;
  bool line_of_sight = true;  // not obstructed by geometry (true when not checked)
  bool obstructed = false;    // !in_view_angle || !line_of_sight
  bool classic_visible = false;  // !obstructed && V >= distance
  // false if no line-of-sight test was given (no scene geometry): line_of_sight is then true by
  // assumption and a sign behind a wall counts as visible when the smoke is thin.
  bool line_of_sight_checked = true;
  // Why the sign is not visible, "" if it is (classicReason).
  std::string reason;
};

// Why a row is not visible, every cause that applies, joined by "; ":
//   "line of sight blocked by scene geometry", "outside the sign's viewing angle",
//   "smoke: V = 4.1 m < distance 6.3 m"; "" if classic_visible.
std::string classicReason(const ClassicRow& r);

// One row per (time, route point, sign), ordered by time, then route, point, sign. `los` is the
// obstruction test (lineOfSight(tracer) with a scene); null = not checked (rows say so:
// line_of_sight_checked = false). Rows are
// computed in parallel (TBB) but each is independent, so results do not depend on the thread count.
std::vector<ClassicRow> classicVisibility(const std::vector<Sign>& signs, const std::vector<Route>& routes,
                                          const std::vector<double>& times, const ExtinctionFn& K,
                                          const LineOfSightFn& los = nullptr, const ClassicParams& params = {});

// Point ASET (study/visibility_rows.h, pointAsetFromSamples): aset_s is the first time no sign is
// visible, nullopt: never within the times. Points in order of first appearance.
using ClassicPointAset = PointAset;
std::vector<ClassicPointAset> classicPointAset(const std::vector<ClassicRow>& rows);
// Earliest point ASET per route (nullopt if no point ever loses every sign). In route order of
// first appearance.
std::vector<RouteAset> classicRouteAset(const std::vector<ClassicRow>& rows);

// CSV (header + one line per row) and JSON ({"format": "smokevis-visibility-classic/1", "rows":
// [...], "aset": {...}}).
std::string classicRowsCsv(const std::vector<ClassicRow>& rows);
nlohmann::json classicRowsJson(const std::vector<ClassicRow>& rows);

// ---- signs and routes file: {"format": "smokevis-signs-routes/1", "signs": [...], "routes": [...]}
// (docs/visibility-classic.md). Throws InputError naming the file and the JSON path.
struct SignsRoutes {
  std::vector<Sign> signs;
  std::vector<Route> routes;
  ClassicParams params;
};
SignsRoutes parseSignsRoutes(const nlohmann::json& j, const std::string& file);
SignsRoutes loadSignsRoutes(const std::string& path);

}  // namespace smokevis
