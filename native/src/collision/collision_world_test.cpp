#include "collision/collision_world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include "collision/test_scene.hpp"
#include "core/error.hpp"
#include "core/scratch_dir.hpp"

namespace semtwin {
namespace {

using test::add_body;
using test::at;
using test::kDeg;
using test::kReference;
using test::json;
using test::shape;

std::set<std::pair<std::string, std::string>> colliding(const CollisionWorld& w, const std::map<std::string, double>& q) {
  std::set<std::pair<std::string, std::string>> out;
  for (const PairDistance& d : w.colliding_pairs(w.pose(at(w, q)))) out.insert({d.body_a, d.body_b});
  return out;
}

bool has(const std::set<std::pair<std::string, std::string>>& pairs, const std::string& a, const std::string& b) {
  return pairs.count({a, b}) || pairs.count({b, a});
}

// ---- exact distances of simple geometry against closed forms ------------------------------------

TEST(CollisionWorld, TwoSpheresMatchTheClosedForm) {
  json s = test::scene();
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 2) / 3;
  const Eigen::Vector3d cb = Eigen::Vector3d(2, 4, 4) + 2.5 * Eigen::Vector3d(2, -1, 0).normalized();
  add_body(s, "a", json::array({shape("sphere", {{"radius", 2}})}), "prismatic", {1, 2, 2});
  add_body(s, "b", json::array({shape("sphere", {{"radius", 1.5}})}), "fixed", {1, 0, 0}, {cb.x(), cb.y(), cb.z()});
  const CollisionWorld w(test::parse(s));
  const int a = w.body_index("a"), b = w.body_index("b");
  for (double v : {-7.0, 0.0, 3.0, 12.0, 40.0}) {
    const PairDistance d = w.distance(a, b, w.pose(at(w, {{"a.joint", v}})));
    const Eigen::Vector3d ca = v * axis;
    const Eigen::Vector3d u = (cb - ca).normalized();
    EXPECT_NEAR(d.distance_mm, (cb - ca).norm() - 3.5, 1e-9) << v;
    EXPECT_FALSE(d.colliding);
    EXPECT_NEAR((d.point_a - (ca + 2 * u)).norm(), 0, 1e-9) << v;
    EXPECT_NEAR((d.point_b - (cb - 1.5 * u)).norm(), 0, 1e-9) << v;
  }
  // At v = 6 the centres are 2.5 mm apart: the spheres overlap.
  const PairDistance hit = w.distance(a, b, w.pose(at(w, {{"a.joint", 6}})));
  EXPECT_TRUE(hit.colliding);
  EXPECT_EQ(hit.distance_mm, 0);
  EXPECT_EQ(w.colliding_pairs(w.pose(at(w, {{"a.joint", 6}}))).size(), 1u);
  EXPECT_TRUE(w.colliding_pairs(w.pose(at(w, {{"a.joint", 0}}))).empty());
}

TEST(CollisionWorld, TurningBoxAgainstAWallMatchesTheClosedForm) {
  json s = test::scene();
  add_body(s, "a", json::array({shape("box", {{"size", {2, 4, 6}}})}), "revolute", {0, 0, 1}, {0, 0, 0}, {-180, 180});
  add_body(s, "wall", json::array({shape("box", {{"size", {2, 20, 20}}})}), "fixed", {1, 0, 0}, {8, 0, 0});
  // Two unit cubes 4 mm apart along y: FCL 0.7's libccd solver reports 3.162 for this, not 3.
  add_body(s, "c", json::array({shape("box", {{"size", {1, 1, 1}}})}), "fixed", {1, 0, 0}, {0, -40, 0});
  add_body(s, "d", json::array({shape("box", {{"size", {1, 1, 1}}})}), "fixed", {1, 0, 0}, {0, -36, 0});
  const CollisionWorld w(test::parse(s));
  for (double deg : {0.0, 17.0, 45.0, 90.0, 133.0, -71.0}) {
    const double t = deg * kDeg;
    const PairDistance d = w.distance(w.body_index("a"), w.body_index("wall"), w.pose(at(w, {{"a.joint", deg}})));
    const double expected = 8 - 1 - (std::abs(std::cos(t)) + 2 * std::abs(std::sin(t)));
    EXPECT_NEAR(d.distance_mm, expected, 1e-9) << deg;
    EXPECT_NEAR(d.point_b.x(), 7, 1e-9) << deg;  // on the wall's face
    EXPECT_NEAR((d.point_a - d.point_b).norm(), d.distance_mm, 1e-9);
  }
  EXPECT_NEAR(w.distance(w.body_index("c"), w.body_index("d")).distance_mm, 3.0, 1e-12);
}

TEST(CollisionWorld, CylinderConeAndTruncatedConeAboveAFloor) {
  json s = test::scene();
  add_body(s, "floor", json::array({shape("box", {{"size", {200, 200, 2}}}, {0, 0, -1})}));
  add_body(s, "cyl", json::array({shape("cylinder", {{"radius", 1}, {"height", 4}})}), "revolute", {0, 1, 0},
           {30, 0, 10}, {-90, 90});
  // A cone with its point down (turned half a turn about x), its point at the body origin.
  add_body(s, "cone", json::array({shape("cone", {{"radius", 1}, {"height", 4}}, {0, 0, 2}, {180, 0, 0})}),
           "prismatic", {0, 0, 1}, {-30, 0, 5});
  // A truncated cone standing on its wide end 4 mm above the floor, beside a wall at x = 3.
  add_body(s, "frustum", json::array({shape("cone", {{"radius", 1}, {"radius_top", 0.5}, {"height", 2}})}), "fixed",
           {1, 0, 0}, {0, 30, 5});
  add_body(s, "wall", json::array({shape("box", {{"size", {2, 10, 10}}})}), "fixed", {1, 0, 0}, {4, 30, 6});
  CollisionWorldOptions options;
  options.frustum_tolerance_mm = 0.002;
  const CollisionWorld w(test::parse(s), options);
  const int floor = w.body_index("floor");
  for (double deg : {0.0, 20.0, 60.0, 90.0}) {
    const double t = deg * kDeg;
    const PairDistance d = w.distance(w.body_index("cyl"), floor, w.pose(at(w, {{"cyl.joint", deg}})));
    EXPECT_NEAR(d.distance_mm, 10 - (2 * std::cos(t) + 1 * std::sin(t)), 1e-6) << deg;
  }
  for (double v : {-4.0, 0.0, 7.5}) {
    const PairDistance d = w.distance(w.body_index("cone"), floor, w.pose(at(w, {{"cone.joint", v}})));
    EXPECT_NEAR(d.distance_mm, 5 + v, 1e-6) << v;
    EXPECT_NEAR((d.point_a - Eigen::Vector3d(-30, 0, 5 + v)).norm(), 0, 1e-6);  // the point
  }
  EXPECT_NEAR(w.distance(w.body_index("frustum"), floor).distance_mm, 4.0, 1e-9);  // flat bottom: exact
  // Against primitives a truncated cone is exact: its bottom rim is 2 mm from the wall.
  EXPECT_NEAR(w.distance(w.body_index("frustum"), w.body_index("wall")).distance_mm, 2.0, 1e-9);
}

// A mesh cube (2 mm, from an OBJ file) against spheres before and after it in the body list, a box
// and another mesh: distances and closest points as for the solid cube.
TEST(CollisionWorld, MeshesFromFilesMeasureLikeTheSolid) {
  const auto dir = scratch_dir("semtwin_collision_world_test");
  std::filesystem::create_directories(dir);
  const std::string cube = (dir / "cube.obj").string();
  {
    std::ofstream f(cube);
    for (int i = 0; i < 8; ++i) f << "v " << (i & 1 ? 1 : -1) << " " << (i & 2 ? 1 : -1) << " " << (i & 4 ? 1 : -1) << "\n";
    f << "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
  }
  json s = test::scene();
  add_body(s, "s1", json::array({shape("sphere", {{"radius", 1}})}), "fixed", {1, 0, 0}, {10, 0.5, 0.2});
  add_body(s, "m", json::array({shape("mesh", {{"file", cube}})}), "prismatic", {1, 0, 0});
  add_body(s, "s2", json::array({shape("sphere", {{"radius", 0.5}})}), "fixed", {1, 0, 0}, {-0.3, 0.4, -6});
  add_body(s, "box", json::array({shape("box", {{"size", {2, 2, 2}}})}), "fixed", {1, 0, 0}, {0.2, 7, 0});
  add_body(s, "m2", json::array({shape("mesh", {{"file", cube}, {"scale", 0.5}})}), "fixed", {1, 0, 0}, {0, 0, 9});
  const CollisionWorld w(test::parse(s));
  const int m = w.body_index("m");
  for (double v : {0.0, 3.0, -2.5}) {
    const CollisionWorld::State st = w.pose(at(w, {{"m.joint", v}}));
    const PairDistance d1 = w.distance(w.body_index("s1"), m, st);
    EXPECT_NEAR(d1.distance_mm, 10 - (v + 1) - 1, 1e-9) << v;
    EXPECT_NEAR((d1.point_a - Eigen::Vector3d(9, 0.5, 0.2)).norm(), 0, 1e-9) << v;  // on the sphere
    EXPECT_NEAR((d1.point_b - Eigen::Vector3d(v + 1, 0.5, 0.2)).norm(), 0, 1e-9) << v;  // on the cube's face
    const PairDistance d2 = w.distance(m, w.body_index("s2"), st);
    const double dx = std::max(0.0, std::abs(-0.3 - v) - 1);
    EXPECT_NEAR(d2.distance_mm, std::hypot(dx, 5.0) - 0.5, 1e-9) << v;
    EXPECT_NEAR((d2.point_a - d2.point_b).norm(), d2.distance_mm, 1e-9) << v;
    EXPECT_NEAR((d2.point_b - Eigen::Vector3d(-0.3, 0.4, -6)).norm(), 0.5, 1e-9) << v;
    const PairDistance d3 = w.distance(m, w.body_index("box"), st);
    EXPECT_NEAR(d3.distance_mm, std::hypot(std::max(0.0, std::abs(v - 0.2) - 2), 5.0), 1e-9) << v;
    const PairDistance d4 = w.distance(m, w.body_index("m2"), st);
    EXPECT_NEAR(d4.distance_mm, std::hypot(std::max(0.0, std::abs(v) - 1.5), 7.5), 1e-9) << v;
  }
  EXPECT_TRUE(w.distance(m, w.body_index("s1"), w.pose(at(w, {{"m.joint", 8.5}}))).colliding);
}

TEST(CollisionWorld, AnUnreadableMeshIsAnErrorNamingTheBody) {
  const auto path = scratch_dir("semtwin_collision_world_test") / "broken.stl";
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path) << "this is no mesh";
  json s = test::scene();
  add_body(s, "part", json::array({shape("mesh", {{"file", path.string()}})}));
  try {
    CollisionWorld w(test::parse(s));
    FAIL() << "no error";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("body 'part', shape 0"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

TEST(CollisionWorld, BadJointValuesLeaveTheLastValidState) {
  CollisionWorld w(load_setup(kReference));
  const Configuration good = at(w, {{"left.b", -2}, {"stage.x", 3}});
  w.set_configuration(good);
  const int probe = w.body_index("left_probe");
  const Eigen::Isometry3d before = w.state().chamber_from_bodies[probe];
  for (double bad : {std::nan(""), std::numeric_limits<double>::infinity(), 200.0}) {
    Configuration q = good;
    q[w.kinematics().joint_index("left.a")] = bad;
    EXPECT_THROW(w.set_configuration(q), InvalidInput) << bad;
    EXPECT_THROW(w.pose(q), InvalidInput) << bad;
    EXPECT_EQ(w.configuration(), good);
    EXPECT_TRUE(w.state().chamber_from_bodies[probe].isApprox(before, 0));
  }
  EXPECT_THROW(w.set_configuration(Configuration::Zero(3)), InvalidInput);
  EXPECT_EQ(w.configuration(), good);
}

// ---- the reference set-up -----------------------------------------------------------------------

TEST(ReferenceScene, PairsCheckedAndExcluded) {
  const CollisionWorld w(load_setup(kReference));
  auto excluded = [&](const std::string& a, const std::string& b) { return !w.is_checked(w.body_index(a), w.body_index(b)); };
  EXPECT_TRUE(excluded("stage_z", "stage_tilt"));      // a joint's two sides
  EXPECT_TRUE(excluded("left_forearm", "left_probe"));
  EXPECT_TRUE(excluded("stage_y", "frame"));           // the set-up's allow-list
  EXPECT_TRUE(excluded("column", "bse_detector"));
  EXPECT_FALSE(excluded("left_probe", "marker"));
  EXPECT_FALSE(excluded("left_probe", "right_probe"));
  EXPECT_FALSE(excluded("stage_tilt", "column"));
  EXPECT_DOUBLE_EQ(w.warning_distance(w.body_index("left_probe"), w.body_index("marker")), 0.5);
  EXPECT_DOUBLE_EQ(w.warning_distance(w.body_index("column"), w.body_index("marker")), 1.0);
  std::set<std::string> moving;
  for (int b : w.moving_bodies()) moving.insert(w.body_names()[b]);
  EXPECT_TRUE(moving.count("left_probe") && moving.count("marker") && moving.count("stage_z"));
  EXPECT_FALSE(moving.count("column") || moving.count("chamber") || moving.count("bse_detector"));
}

// At home the probe tips hover 1 mm above the cubes at (0, +-2): nothing touches and nothing is
// within its warning distance; lowering a probe by left.b brings the warning, then the contact.
TEST(ReferenceScene, AtHomeNothingTouchesOrComesClose) {
  const CollisionWorld w(load_setup(kReference));
  EXPECT_TRUE(colliding(w, {}).empty());
  EXPECT_TRUE(w.warnings(w.pose(at(w, {}))).empty());
  EXPECT_TRUE(has(colliding(w, {{"left.b", 2}}), "marker", "left_probe"));
}

TEST(ReferenceScene, ProbeTipDrivenIntoTheMarker) {
  const CollisionWorld w(load_setup(kReference));
  // left.b tips the probe down: above the cube at +1 deg, into it at +3 deg.
  EXPECT_FALSE(has(colliding(w, {{"left.b", 1}}), "marker", "left_probe"));
  EXPECT_TRUE(has(colliding(w, {{"left.b", 3}}), "marker", "left_probe"));
  // With the probe drawn back by left.c beyond the last cube, it goes down to the plate.
  EXPECT_FALSE(has(colliding(w, {{"left.b", 3}, {"left.c", 5}}), "marker", "left_probe"));
  EXPECT_TRUE(has(colliding(w, {{"left.b", 4}, {"left.c", 5}}), "marker", "left_probe"));
  // The distance readout from the tip to the marker grows as the probe is lifted.
  const MeasureTarget tip = w.target("left.tip"), marker = w.target("body:marker");
  double previous = 0;
  for (double b : {0.0, -1.0, -2.0, -3.0}) {
    const double d = w.measure(tip, marker, w.pose(at(w, {{"left.b", b}}))).distance_mm;
    EXPECT_GT(d, previous - 1e-12) << b;
    previous = d;
  }
}

TEST(ReferenceScene, StageTiltedIntoTheColumnAndDetector) {
  const CollisionWorld w(load_setup(kReference));
  const std::map<std::string, double> lifted = {{"left.b", -2}, {"right.b", -2}};
  auto with = [&](std::map<std::string, double> q) {
    q.insert(lifted.begin(), lifted.end());
    return colliding(w, q);
  };
  EXPECT_TRUE(with({{"stage.z", 20}, {"stage.tilt", 30}}).empty());
  const auto z3 = with({{"stage.z", 3}, {"stage.tilt", 30}});  // minimum working distance
  EXPECT_TRUE(has(z3, "bse_detector", "stage_tilt"));
  EXPECT_TRUE(has(z3, "column", "left_arm"));
  const auto z3_45 = with({{"stage.z", 3}, {"stage.tilt", 45}});
  EXPECT_TRUE(has(z3_45, "column", "marker"));
  EXPECT_TRUE(has(z3_45, "column", "left_base"));
}

// Found by the consistency test below: with FCL's polytope for the column's cone this was reported
// 0.36 mm apart while the marker's corner is inside the cone.
TEST(ReferenceScene, MarkerCuttingIntoTheColumnConeCollides) {
  const semtwin::Setup setup = load_setup(kReference);
  const CollisionWorld w(setup);
  const Configuration q =
      at(w, {{"stage.z", 4.321}, {"stage.tilt", 43.111}, {"stage.y", 24.182}, {"stage.x", 1.682}, {"stage.rz", 213.484}});
  const KinematicTree& k = w.kinematics();
  // Sample the marker's box surfaces against the cone's closed form (radius 6 at z = 0 to 35 at 30).
  bool inside = false;
  const Eigen::Isometry3d chamber_from_marker = k.chamber_from_body("marker", q);
  for (const Shape& sh : setup.find_body("marker")->shapes)
    for (int face = 0; face < 6 && !inside; ++face)
      for (double u = -1; u <= 1 && !inside; u += 0.05)
        for (double v = -1; v <= 1 && !inside; v += 0.05) {
          Eigen::Vector3d p;
          const int axis = face / 2;
          p[axis] = (face % 2 ? 0.5 : -0.5) * sh.size[axis];
          p[(axis + 1) % 3] = 0.5 * u * sh.size[(axis + 1) % 3];
          p[(axis + 2) % 3] = 0.5 * v * sh.size[(axis + 2) % 3];
          const Eigen::Vector3d c = chamber_from_marker * sh.body_from_shape * p;
          inside = c.z() >= 0 && c.z() <= 30 && std::hypot(c.x(), c.y()) < 6 + 29 * c.z() / 30;
        }
  ASSERT_TRUE(inside);
  EXPECT_TRUE(has(colliding(w, {{"stage.z", 4.321}, {"stage.tilt", 43.111}, {"stage.y", 24.182}, {"stage.x", 1.682},
                                {"stage.rz", 213.484}}),
                  "column", "marker"));
  EXPECT_TRUE(w.distance(w.body_index("column"), w.body_index("marker"), w.pose(q)).colliding);
}

TEST(ReferenceScene, ProbesCrossed) {
  const CollisionWorld w(load_setup(kReference));
  const int l = w.body_index("left_probe"), r = w.body_index("right_probe");
  std::map<std::string, double> q = {{"left.b", -2}, {"right.b", -2}, {"left.c", 6}, {"right.c", 6}};
  EXPECT_GT(w.distance(l, r, w.pose(at(w, q))).distance_mm, 3.0);
  q["left.c"] = q["right.c"] = 8;
  EXPECT_TRUE(has(colliding(w, q), "left_probe", "right_probe"));
  EXPECT_TRUE(w.distance(l, r, w.pose(at(w, q))).colliding);
}

// Closest points lie on their bodies and are the distance apart; clearance is the least distance to
// any checked partner; warnings are the pairs under their distance.
TEST(ReferenceScene, DistancesClearancesAndWarningsAgree) {
  const CollisionWorld w(load_setup(kReference));
  std::mt19937 rng(7);
  const KinematicTree& k = w.kinematics();
  for (int trial = 0; trial < 20; ++trial) {
    Configuration q(k.dof());
    for (int i = 0; i < k.dof(); ++i) {
      std::uniform_real_distribution<double> u(k.joint(i).lower, k.joint(i).upper);
      q[i] = u(rng);
    }
    const CollisionWorld::State st = w.pose(q);
    const std::vector<PairDistance> near = w.distances_below(30.0, st);
    for (const PairDistance& d : near) {
      if (d.colliding) continue;
      EXPECT_NEAR((d.point_a - d.point_b).norm(), d.distance_mm, 1e-6) << d.body_a << " " << d.body_b;
      MeasureTarget pa, pb;
      pa.point = d.point_a;
      pb.point = d.point_b;
      // FCL's GJK ends with closest points that are blends of support points: on a curved surface
      // they may sit a few micrometres inside it, and the distance (taken between them) may come out
      // that much short. So: each point on its body, and the other body the pair's distance from it,
      // to 5 micrometres.
      EXPECT_LT(w.measure(pa, w.target("body:" + d.body_a), st).distance_mm, 5e-3) << d.body_a << " " << d.body_b;
      EXPECT_LT(w.measure(pb, w.target("body:" + d.body_b), st).distance_mm, 5e-3) << d.body_a << " " << d.body_b;
      EXPECT_NEAR(w.measure(pa, w.target("body:" + d.body_b), st).distance_mm, d.distance_mm, 5e-3) << d.body_a << " " << d.body_b;
      EXPECT_NEAR(w.measure(pb, w.target("body:" + d.body_a), st).distance_mm, d.distance_mm, 5e-3) << d.body_a << " " << d.body_b;
    }
    for (std::size_t i = 1; i < near.size(); ++i) EXPECT_LE(near[i - 1].distance_mm, near[i].distance_mm);
    const std::vector<PairDistance> all = w.clearances(st);
    ASSERT_EQ(all.size(), w.moving_bodies().size());
    for (std::size_t i = 0; i < all.size(); ++i) {
      const PairDistance one = w.clearance(w.moving_bodies()[i], st);
      EXPECT_EQ(all[i].a, w.moving_bodies()[i]);
      EXPECT_NEAR(all[i].distance_mm, one.distance_mm, 1e-9) << all[i].body_a;
      if (!all[i].colliding) EXPECT_NEAR((all[i].point_a - all[i].point_b).norm(), all[i].distance_mm, 1e-6);
      MeasureTarget own;
      own.point = all[i].point_a;
      if (!all[i].colliding) EXPECT_LT(w.measure(own, w.target("body:" + all[i].body_a), st).distance_mm, 5e-3);
    }
    for (int body : w.moving_bodies()) {
      double brute = std::numeric_limits<double>::infinity();
      for (const auto& [a, b] : w.checked_pairs())
        if (a == body || b == body) brute = std::min(brute, w.distance(a, b, st).distance_mm);
      EXPECT_NEAR(w.clearance(body, st).distance_mm, brute, 1e-6) << w.body_names()[body];
    }
    std::set<std::pair<int, int>> warned;
    for (const ProximityWarning& pw : w.warnings(st)) {
      warned.insert({pw.pair.a, pw.pair.b});
      EXPECT_LT(pw.pair.distance_mm, pw.warning_distance_mm + 1e-12);
    }
    for (const auto& [a, b] : w.checked_pairs()) {
      const PairDistance d = w.distance(a, b, st);
      EXPECT_EQ(warned.count({a, b}) == 1, d.colliding || d.distance_mm < w.warning_distance(a, b))
          << w.body_names()[a] << " " << w.body_names()[b] << " " << d.distance_mm;
    }
  }
}

TEST(ReferenceScene, ProximityWarningForAProbeNearTheSample) {
  const CollisionWorld w(load_setup(kReference));
  // left.b = 1 deg lowers the tip to some 0.45 mm above the cube below it.
  const CollisionWorld::State st = w.pose(at(w, {{"left.b", 1}, {"right.b", -3}}));
  const double gap = w.distance(w.body_index("left_probe"), w.body_index("marker"), st).distance_mm;
  ASSERT_GT(gap, 0);
  ASSERT_LT(gap, 0.5);
  bool found = false;
  for (const ProximityWarning& pw : w.warnings(st))
    if (pw.pair.body_a == "marker" && pw.pair.body_b == "left_probe") {
      found = true;
      EXPECT_DOUBLE_EQ(pw.warning_distance_mm, 0.5);
      EXPECT_NEAR(pw.pair.distance_mm, gap, 1e-9);
    }
  EXPECT_TRUE(found);
}

TEST(ReferenceScene, Measurements) {
  const CollisionWorld w(load_setup(kReference));
  const Configuration q = at(w, {{"left.b", -2}, {"right.c", 3}});
  const CollisionWorld::State st = w.pose(q);
  const Eigen::Vector3d l = w.kinematics().chamber_from_frame("left.tip", q).translation();
  const Eigen::Vector3d r = w.kinematics().chamber_from_frame("right.tip", q).translation();
  const Measurement tips = w.measure(w.target("left.tip"), w.target("right.tip"), st);
  EXPECT_NEAR(tips.distance_mm, (l - r).norm(), 1e-12);
  EXPECT_NEAR((tips.point_a - l).norm(), 0, 1e-12);
  // 3 mm above the centre of the marker's top face: 2 mm above the centre cube (1 mm tall).
  const Eigen::Vector3d top = w.kinematics().chamber_from_frame("marker", q) * Eigen::Vector3d(0, 0, 3);
  MeasureTarget p;
  p.point = top;
  const Measurement above = w.measure(p, w.target("body:marker"), st);
  EXPECT_NEAR(above.distance_mm, 2.0, 1e-6);
  EXPECT_FALSE(above.inside);
  p.point = w.kinematics().chamber_from_frame("marker", q) * Eigen::Vector3d(4, 4, -1);
  EXPECT_TRUE(w.measure(p, w.target("body:marker"), st).inside);
  EXPECT_EQ(w.target("marker").kind, MeasureTarget::Kind::Frame);  // a frame and a body: the frame
  EXPECT_EQ(w.target("body:marker").kind, MeasureTarget::Kind::Body);
  EXPECT_EQ(w.target("left_probe").kind, MeasureTarget::Kind::Body);
  EXPECT_THROW(w.target("nothing"), InvalidInput);
  EXPECT_THROW(w.target("frame:left_probe"), InvalidInput);
}

}  // namespace
}  // namespace semtwin
