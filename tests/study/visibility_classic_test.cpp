// Classic (Jin / FDSVisMap) visibility: analytic cases.
#include "study/visibility_classic.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/scene_loader.h"

using namespace smokevis;

namespace {

Sign makeSign(const std::string& id, SignType type, Vec3 pos, Vec3 normal, bool omni = false) {
  Sign s;
  s.id = id;
  s.type = type;
  s.position = pos;
  s.normal = normal;
  s.omni = omni;
  return s;
}

Route makeRoute(const std::string& id, std::vector<Vec3> pts, float spacing = 0) {
  Route r;
  r.id = id;
  r.polyline = std::move(pts);
  r.spacing = spacing;
  return r;
}

ExtinctionFn uniform(float k) {
  return [k](const Vec3&, double) { return k; };
}

}  // namespace

// Homogeneous extinction K: V = C/K exactly (C = 8 emitting, 3 reflecting), capped at V_max.
TEST(VisibilityClassic, HomogeneousGivesCOverK) {
  const std::vector<Sign> signs = {makeSign("exit", SignType::Emitting, {10, 1, 2}, {-1, 0, 0}),
                                   makeSign("info", SignType::Reflecting, {10, 1.2f, 2}, {-1, 0, 0})};
  const std::vector<Route> routes = {makeRoute("r", {{5, 1, 1.8f}, {9, 1, 1.8f}}, 1.0f)};
  for (float K : {0.37f, 0.5f, 1.0f, 2.5f, 7.0f}) {
    const auto rows = classicVisibility(signs, routes, {0.0}, uniform(K));
    ASSERT_EQ(rows.size(), 10u);  // 5 points x 2 signs
    for (const ClassicRow& r : rows) {
      EXPECT_DOUBLE_EQ(r.k_mean, double(K));
      const double C = r.sign == "exit" ? 8.0 : 3.0;
      EXPECT_EQ(r.c_factor, C);
      EXPECT_DOUBLE_EQ(r.visibility_m, std::min(C / double(K), 30.0));
      EXPECT_EQ(r.classic_visible, r.visibility_m >= r.distance_m);
      EXPECT_FALSE(r.obstructed);
    }
  }
  // The V_max cap: C/K = 160 and 60 m at K = 0.05, 30 m for K = 0.
  for (float K : {0.05f, 0.0f}) {
    const auto rows = classicVisibility(signs, routes, {0.0}, uniform(K));
    for (const ClassicRow& r : rows) EXPECT_DOUBLE_EQ(r.visibility_m, 30.0);
  }
  ClassicParams p;
  p.v_max = 12.0f;
  const auto rows = classicVisibility(signs, routes, {0.0}, uniform(0.5f), nullptr, p);
  EXPECT_DOUBLE_EQ(rows[0].visibility_m, 12.0);  // emitting: min(16, 12)
  EXPECT_DOUBLE_EQ(rows[1].visibility_m, 6.0);   // reflecting: 3/0.5
}

// Visible iff V >= distance: reflecting sign in K = 0.5 (V = 6 m).
TEST(VisibilityClassic, VisibleIffVisibilityExceedsDistance) {
  const std::vector<Sign> signs = {makeSign("s", SignType::Reflecting, {0, 0, 0}, {1, 0, 0})};
  const std::vector<Route> routes = {makeRoute("r", {{5.9f, 0, 0}, {6.1f, 0, 0}})};
  const auto rows = classicVisibility(signs, routes, {0.0}, uniform(0.5f));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_TRUE(rows[0].classic_visible);
  EXPECT_FALSE(rows[1].classic_visible);
  EXPECT_EQ(rows[0].reason, "");
  EXPECT_EQ(rows[1].reason, "smoke: V = 6 m < distance 6.1 m");
}

// A linear field along the line of sight: the midpoint rule gives the exact mean.
TEST(VisibilityClassic, PathAveragedExtinctionOfLinearField) {
  auto K = [](const Vec3& p) { return 0.2f + 0.3f * p.x; };
  const double kbar = pathAveragedExtinction(K, Vec3(1, 0, 0), Vec3(9, 0, 0), 0.05f);
  EXPECT_NEAR(kbar, 0.2 + 0.3 * 5.0, 1e-5);
  // A step: half the path at K = 2, half clear, gives K̄ = 1 → V = 8 m for an emitting sign.
  auto step = [](const Vec3& p) { return p.x < 5.0f ? 2.0f : 0.0f; };
  EXPECT_NEAR(pathAveragedExtinction(step, Vec3(0, 0, 0), Vec3(10, 0, 0), 0.05f), 1.0, 1e-6);
}

// An obstruction hides the sign even with clear air; the line-of-sight test gets the sign centre.
TEST(VisibilityClassic, ObstructionHidesSign) {
  const std::vector<Sign> signs = {makeSign("exit", SignType::Emitting, {10, 1, 2}, {-1, 0, 0})};
  const std::vector<Route> routes = {makeRoute("r", {{2, 0.2f, 1.8f}, {2, 1.8f, 1.8f}}, 0.4f)};
  // A partition from the floor to z = 2.5 at x = 5, covering y < 0.9.
  const Bounds3 wall{{4.9f, -1, 0}, {5.1f, 0.9f, 2.5f}};
  LineOfSightFn los = [&](const Vec3& a, const Vec3& b) {
    Ray r{a, b - a, 1.0f};
    float t0, t1;
    return !wall.intersect(r, &t0, &t1);
  };
  const auto rows = classicVisibility(signs, routes, {0.0}, uniform(0.0f), los);
  ASSERT_EQ(rows.size(), 5u);  // y = 0.2, 0.6, 1.0, 1.4, 1.8
  for (const ClassicRow& r : rows) {
    // The sightline from (2, y) to (10, 1) crosses x = 5 at y' = y + (1 − y)·3/8.
    const float ycross = r.position.y + (1.0f - r.position.y) * 3.0f / 8.0f;
    EXPECT_EQ(r.line_of_sight, ycross > 0.9f) << r.position.y;
    EXPECT_EQ(r.classic_visible, r.line_of_sight);
    EXPECT_DOUBLE_EQ(r.visibility_m, 30.0);  // V itself is reported regardless of the mask
  }
  EXPECT_FALSE(rows[0].classic_visible);
  EXPECT_TRUE(rows[4].classic_visible);
  EXPECT_EQ(rows[0].reason, "line of sight blocked by scene geometry");
  EXPECT_TRUE(rows[0].line_of_sight_checked);
}

// The same partition as scene geometry, through lineOfSight (the test the visibility study and
// `visibility-classic --scene` use), with the sign hung on an end wall at x = 10: the partition
// blocks exactly the sight lines crossing it, the wall the sign hangs on blocks none. Without a
// test nothing is blocked and the rows say it was not checked.
TEST(VisibilityClassic, SceneGeometryBlocksLineOfSight) {
  const Scene scene = loadSceneFromString(R"({
    "format": "smokevis-scene/1",
    "materials": {"wall": {"reflectance": {"constant": 0.5}}},
    "objects": [
      {"type": "quad", "name": "partition", "material": "wall",
       "vertices": [[5, -1, 0], [5, 0.9, 0], [5, 0.9, 2.5], [5, -1, 2.5]]},
      {"type": "quad", "name": "end_wall", "material": "wall",
       "vertices": [[10, -1, 0], [10, 3, 0], [10, 3, 2.5], [10, -1, 2.5]]}]})",
                                          ".", "wall.json");
  const RayTracer tracer(scene);
  const std::vector<Sign> signs = {makeSign("exit", SignType::Emitting, {10, 1, 2}, {-1, 0, 0})};
  const std::vector<Route> routes = {makeRoute("r", {{2, 0.2f, 1.8f}, {2, 1.8f, 1.8f}}, 0.4f)};
  const auto rows = classicVisibility(signs, routes, {0.0}, uniform(0.0f), lineOfSight(tracer));
  ASSERT_EQ(rows.size(), 5u);
  for (const ClassicRow& r : rows) {
    const float ycross = r.position.y + (1.0f - r.position.y) * 3.0f / 8.0f;  // at x = 5
    EXPECT_TRUE(r.line_of_sight_checked);
    EXPECT_EQ(r.line_of_sight, ycross > 0.9f) << r.position.y;
    EXPECT_EQ(r.obstructed, !r.line_of_sight);
    EXPECT_EQ(r.classic_visible, r.line_of_sight);
    EXPECT_EQ(r.reason, r.line_of_sight ? "" : "line of sight blocked by scene geometry") << r.position.y;
  }
  EXPECT_FALSE(rows[0].classic_visible);  // y = 0.2: crosses x = 5 at y = 0.5
  EXPECT_TRUE(rows[4].classic_visible);   // y = 1.8: at y = 1.5
  for (const ClassicRow& r : classicVisibility(signs, routes, {0.0}, uniform(0.0f))) {
    EXPECT_FALSE(r.line_of_sight_checked);
    EXPECT_TRUE(r.classic_visible);
  }
}

// Viewing angle: a sign is seen only from in front, within its half-angle; omni signs from anywhere.
TEST(VisibilityClassic, ViewingAngleMask) {
  Sign s = makeSign("s", SignType::Emitting, {0, 0, 0}, {1, 0, 0});
  EXPECT_TRUE(s.facing({5, 0, 0}));
  EXPECT_TRUE(s.facing({1, 4, 0}));   // 76° off the normal, within 90°
  EXPECT_FALSE(s.facing({-1, 0, 0}));  // behind
  EXPECT_FALSE(s.facing({0, 3, 0}));   // exactly edge-on
  s.half_angle_deg = 30;
  EXPECT_TRUE(s.facing({1, std::tan(25 * kPi / 180), 0}));
  EXPECT_FALSE(s.facing({1, std::tan(35 * kPi / 180), 0}));
  Sign omni = makeSign("o", SignType::Emitting, {0, 0, 0}, {1, 0, 0}, true);
  EXPECT_TRUE(omni.facing({-3, 0, 0}));
  const std::vector<Route> routes = {makeRoute("r", {{2, 0, 0}, {-2, 0, 0}})};
  const auto rows = classicVisibility({s, omni}, routes, {0.0}, uniform(0.0f));
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_TRUE(rows[0].classic_visible);   // (2,0,0) sees s
  EXPECT_TRUE(rows[1].classic_visible);   // ... and omni
  EXPECT_FALSE(rows[2].classic_visible);  // (-2,0,0) is behind s
  EXPECT_FALSE(rows[2].in_view_angle);
  EXPECT_TRUE(rows[2].obstructed);
  EXPECT_TRUE(rows[3].classic_visible);
}

// ASET on a synthetic time series: K(t) = 0.1·t everywhere, one emitting sign: a point at distance
// d sees it while 8/(0.1 t) >= d, i.e. t <= 80/d.
TEST(VisibilityClassic, AsetOnSyntheticTimeSeries) {
  const std::vector<Sign> signs = {makeSign("exit", SignType::Emitting, {0, 0, 0}, {1, 0, 0})};
  const std::vector<Route> routes = {makeRoute("r", {{1, 0, 0}, {2, 0, 0}, {4, 0, 0}, {8, 0, 0}})};
  std::vector<double> times;
  for (int t = 0; t <= 60; ++t) times.push_back(t);
  ExtinctionFn K = [](const Vec3&, double t) { return float(0.1 * t); };
  const auto rows = classicVisibility(signs, routes, times, K);
  const auto aset = classicPointAset(rows);
  ASSERT_EQ(aset.size(), 4u);
  EXPECT_FALSE(aset[0].aset_s.has_value());  // d = 1: lost at t > 80 s, after the last time
  ASSERT_TRUE(aset[1].aset_s && aset[2].aset_s && aset[3].aset_s);
  EXPECT_DOUBLE_EQ(*aset[1].aset_s, 41.0);  // d = 2
  EXPECT_DOUBLE_EQ(*aset[2].aset_s, 21.0);  // d = 4
  EXPECT_DOUBLE_EQ(*aset[3].aset_s, 11.0);  // d = 8
  // The true loss (t = 80/d, exclusive) lies between the evaluated time before ASET and ASET.
  ASSERT_TRUE(aset[1].seen_until_s && aset[3].seen_until_s);
  EXPECT_DOUBLE_EQ(*aset[1].seen_until_s, 40.0);
  EXPECT_DOUBLE_EQ(*aset[3].seen_until_s, 10.0);
  const auto route = classicRouteAset(rows);
  ASSERT_EQ(route.size(), 1u);
  EXPECT_EQ(route[0].route, "r");
  ASSERT_TRUE(route[0].aset_s && route[0].seen_until_s);
  EXPECT_DOUBLE_EQ(*route[0].aset_s, 11.0);
  EXPECT_DOUBLE_EQ(*route[0].seen_until_s, 10.0);  // the route is lost in (10, 11] s
  const nlohmann::json j = classicRowsJson(rows);
  EXPECT_EQ(j["aset"]["routes"][0]["aset_s"], 11.0);
  EXPECT_EQ(j["aset"]["routes"][0]["seen_until_s"], 10.0);
  EXPECT_TRUE(j["aset"]["points"][0]["seen_until_s"].is_null());  // never lost
  // A second sign close to the far point keeps it in sight: its ASET becomes that of the new sign.
  std::vector<Sign> two = signs;
  two.push_back(makeSign("exit2", SignType::Reflecting, {9, 0, 0}, {-1, 0, 0}));
  const auto a2 = classicPointAset(classicVisibility(two, routes, times, K));
  EXPECT_DOUBLE_EQ(*a2[3].aset_s, 31.0);  // d = 1 to a reflecting sign: 3/(0.1 t) >= 1 until t = 30
}

TEST(VisibilityClassic, RouteResampling) {
  const Route r = makeRoute("r", {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}}, 0.4f);
  const auto p = r.points();
  ASSERT_EQ(p.size(), 6u);
  EXPECT_NEAR(p[1].x, 0.4f, 1e-6f);
  EXPECT_NEAR(p[3].x, 1.0f, 1e-6f);
  EXPECT_NEAR(p[3].y, 0.2f, 1e-6f);
  EXPECT_EQ(p[5], Vec3(1, 1, 0));
}

TEST(VisibilityClassic, SignsRoutesFile) {
  const nlohmann::json j = nlohmann::json::parse(R"({
    "format": "smokevis-signs-routes/1",
    "signs": [{"id": "exit", "type": "emitting", "position": [9.9, 1, 2.2], "normal": [-1, 0, 0]},
              {"id": "wall", "type": "reflecting", "position": [5, 1.99, 1.6], "normal": [0, -1, 0],
               "half_angle_deg": 80, "object": "wall_sign"}],
    "routes": [{"id": "centre", "points": [[0.5, 1, 0], [9.5, 1, 0]], "eye_height": 1.8, "spacing": 0.5}]
  })");
  const SignsRoutes sr = parseSignsRoutes(j, "sr.json");
  ASSERT_EQ(sr.signs.size(), 2u);
  EXPECT_EQ(sr.signs[1].cFactor(), 3.0f);
  EXPECT_EQ(sr.signs[1].object, "wall_sign");
  ASSERT_EQ(sr.routes.size(), 1u);
  EXPECT_FLOAT_EQ(sr.routes[0].polyline[0].z, 1.8f);
  EXPECT_EQ(sr.routes[0].points().size(), 19u);
  auto err = [](const std::string& text) {
    try {
      parseSignsRoutes(nlohmann::json::parse(text), "sr.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(err(R"({"signs": [{"id": "a", "type": "glowing", "position": [0,0,0], "omni": true}], "routes": [{"points": [[0,0,0]]}]})")
                .find("/signs/0/type"),
            std::string::npos);
  EXPECT_NE(err(R"({"signs": [{"id": "a", "type": "emitting", "position": [0,0,0]}], "routes": [{"points": [[0,0,0]]}]})")
                .find("/signs/0/normal"),
            std::string::npos);
  EXPECT_NE(err(R"({"signs": [{"id": "a", "type": "emitting", "position": [0,0,0], "omni": true, "colour": 1}], "routes": [{"points": [[0,0,0]]}]})")
                .find("/signs/0/colour"),
            std::string::npos);
  EXPECT_NE(err(R"({"signs": [{"id": "a", "type": "emitting", "position": [0,0], "omni": true}], "routes": [{"points": [[0,0,0]]}]})")
                .find("/signs/0/position"),
            std::string::npos);
  // Bounds that keep a study finite: a sign 10 000 km away, 1e21 observer points on a 9 m route.
  EXPECT_NE(err(R"({"signs": [{"id": "a", "type": "emitting", "position": [1e8,0,0], "omni": true}], "routes": [{"points": [[0,0,0]]}]})")
                .find("/signs/0/position/0: expected a finite coordinate within 1e7 m"),
            std::string::npos);
  EXPECT_NE(err(R"({"signs": [{"id": "a", "type": "emitting", "position": [0,0,0], "omni": true}], "routes": [{"points": [[0.5,1,1.8],[9.5,1,1.8]], "spacing": 1e-20}]})")
                .find("/routes/0/spacing: spacing"),
            std::string::npos);
}

TEST(VisibilityClassic, PathAveragedExtinctionCapsItsSamples) {
  // 2e7 m at a 1e-4 m step would be 2e11 samples: capped at kMaxSightSamples, still the mean.
  long calls = 0;
  const double k = pathAveragedExtinction([&](const Vec3&) { ++calls; return 0.5f; }, Vec3(-1e7f, 0, 0), Vec3(1e7f, 0, 0), 1e-4f);
  EXPECT_EQ(calls, kMaxSightSamples);
  EXPECT_DOUBLE_EQ(k, 0.5);
}

TEST(VisibilityClassic, CsvAndJson) {
  const std::vector<Sign> signs = {makeSign("exit", SignType::Emitting, {0, 0, 0}, {1, 0, 0})};
  const std::vector<Route> routes = {makeRoute("r", {{2, 0, 0}})};
  const auto rows = classicVisibility(signs, routes, {0.0, 10.0}, [](const Vec3&, double t) { return float(t); });
  const std::string csv = classicRowsCsv(rows);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "time_s,route,point,x,y,z,sign,sign_type,distance_m,k_mean,c_factor,visibility_m,in_view_angle,"
            "line_of_sight,obstructed,classic_visible,line_of_sight_checked,reason");
  EXPECT_NE(csv.find("\n0,r,0,2,0,0,exit,emitting,2,0,8,30,1,1,0,1,0,\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\n10,r,0,2,0,0,exit,emitting,2,10,8,0.8,1,1,0,0,0,smoke: V = 0.8 m < distance 2 m\n"),
            std::string::npos)
      << csv;
  const auto j = classicRowsJson(rows);
  EXPECT_EQ(j["rows"].size(), 2u);
  EXPECT_EQ(j["rows"][1]["reason"], "smoke: V = 0.8 m < distance 2 m");
  EXPECT_EQ(j["rows"][1]["line_of_sight_checked"], false);
  EXPECT_EQ(j["aset"]["points"][0]["aset_s"], 10.0);
  EXPECT_EQ(j["aset"]["routes"][0]["aset_s"], 10.0);
}
