#include "collision/motion_limit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "collision/test_scene.hpp"
#include "core/error.hpp"

namespace semtwin {
namespace {

using test::add_body;
using test::at;
using test::kDeg;
using test::kReference;
using test::json;
using test::shape;

double value(const CollisionWorld& w, const Configuration& q, const std::string& joint) {
  return q[w.kinematics().joint_index(joint)];
}

// The 1.96 mm marker plate with its top face at z = 0 (a 0.5 mm cube in its middle), and a needle:
// a thin cone, point down, whose point is its body's origin, 3 mm off the plate's centre.
json plate_and_needle() {
  json s = test::scene({0, 0, 0});
  add_body(s, "needle",
           json::array({shape("cone", {{"radius", 0.05}, {"height", 2}}, {0, 0, 1}, {180, 0, 0}),
                        shape("cylinder", {{"radius", 0.05}, {"height", 4}}, {0, 0, 4})}),
           "prismatic", {0, 0, 1}, {3, 0, 0}, {-10, 10});
  return s;
}

TEST(MotionLimit, AFastNeedleStopsOnAThinPlateInsteadOfTunnelling) {
  const CollisionWorld w(test::parse(plate_and_needle()));
  const Configuration from = at(w, {{"needle.joint", 3}});
  const Configuration to = at(w, {{"needle.joint", -8}});  // the whole needle below the plate
  ASSERT_TRUE(w.colliding_pairs(w.pose(from)).empty());
  ASSERT_TRUE(w.colliding_pairs(w.pose(to)).empty());  // checking only the ends would let it through
  MotionOptions o;
  o.quantise = false;
  const MotionLimit r = limit_motion(w, from, to, o);
  EXPECT_FALSE(r.reached);
  EXPECT_EQ(w.body_names()[r.stopped_a], "marker");
  EXPECT_EQ(w.body_names()[r.stopped_b], "needle");
  const double z = value(w, r.q, "needle.joint");  // the point's height above the plate
  EXPECT_GE(z, 0.0);
  EXPECT_LE(z, o.tolerance_mm + 1e-9);
  EXPECT_NEAR(r.fraction, (3 - z) / 11, 1e-12);
  EXPECT_NEAR(r.distance_mm, z, 1e-9);
  EXPECT_TRUE(w.colliding_pairs(w.pose(r.q)).empty());
  EXPECT_LT(r.distance_queries, 100);

  // With a clearance it stops that far above; quantised, on the joint's step grid.
  o.clearance_mm = 0.5;
  o.quantise = true;
  const MotionLimit c = limit_motion(w, from, to, o);
  const double zc = value(w, c.q, "needle.joint");
  EXPECT_GE(zc, 0.5 - 1e-9);
  EXPECT_LE(zc, 0.5 + o.tolerance_mm + 1e-6);
  EXPECT_NEAR(std::round(zc / 1e-6) * 1e-6, zc, 1e-12);
}

// A needle at the end of a 20 mm arm swings through 60 degrees in one request; its point's circle
// dips 0.5 mm into the plate's top face, and both ends of the swing are clear of the plate.
TEST(MotionLimit, ASwingingArmStopsWhereItsPointMeetsThePlate) {
  json s = test::scene({0, 0, 0});
  add_body(s, "arm", json::array({shape("cone", {{"radius", 0.05}, {"height", 2}}, {0, 0, -19}, {180, 0, 0})}),
           "revolute", {0, 1, 0}, {0, 0, 19.5}, {-90, 90});
  const CollisionWorld w(test::parse(s));
  const Configuration from = at(w, {{"arm.joint", -30}}), to = at(w, {{"arm.joint", 30}});
  ASSERT_TRUE(w.colliding_pairs(w.pose(from)).empty());
  ASSERT_TRUE(w.colliding_pairs(w.pose(to)).empty());
  MotionOptions o;
  o.quantise = false;
  const MotionLimit r = limit_motion(w, from, to, o);
  ASSERT_FALSE(r.reached);
  // The point is 19.5 - 20 cos(theta) above the plate's top face, over the plate while |x| < 5.
  const double theta = value(w, r.q, "arm.joint");
  const double height = 19.5 - 20 * std::cos(theta * kDeg);
  EXPECT_GE(height, 0);
  EXPECT_LE(height, o.tolerance_mm + 1e-6);
  EXPECT_NEAR(theta, -std::acos(19.5 / 20) / kDeg, 0.02);  // 0.013 deg per micrometre of height here
  EXPECT_TRUE(w.colliding_pairs(w.pose(r.q)).empty());
}

TEST(MotionLimit, FreeMotionIsReached) {
  const CollisionWorld w(test::parse(plate_and_needle()));
  const MotionLimit r = limit_motion(w, at(w, {{"needle.joint", 3}}), at(w, {{"needle.joint", 9}}));
  EXPECT_TRUE(r.reached);
  EXPECT_EQ(r.fraction, 1.0);
  EXPECT_EQ(r.stopped_a, -1);
  EXPECT_NEAR(value(w, r.q, "needle.joint"), 9, 1e-9);
}

TEST(MotionLimit, APairInContactAtTheStartMayOnlyComeApart) {
  const CollisionWorld w(test::parse(plate_and_needle()));
  const Configuration inside = at(w, {{"needle.joint", -0.3}});  // point 0.3 mm into the plate
  ASSERT_FALSE(w.colliding_pairs(w.pose(inside)).empty());
  const MotionLimit out = limit_motion(w, inside, at(w, {{"needle.joint", 4}}));
  EXPECT_TRUE(out.reached);
  ASSERT_EQ(out.start_collisions.size(), 1u);
  const MotionLimit deeper = limit_motion(w, inside, at(w, {{"needle.joint", -0.5}}));
  EXPECT_FALSE(deeper.reached);
  EXPECT_EQ(deeper.fraction, 0);
  EXPECT_EQ(w.body_names()[deeper.stopped_b], "needle");
  // Pushed on down through the plate, it would come out below only after 7.7 mm of travel, far
  // beyond the escape allowance: refused.
  MotionOptions o;
  o.escape_mm = 2;
  const MotionLimit through = limit_motion(w, inside, at(w, {{"needle.joint", -9}}), o);
  EXPECT_FALSE(through.reached);
  EXPECT_EQ(through.fraction, 0);
}

TEST(MotionLimit, FullTurnJointsTakeTheShortWayRound) {
  json s = test::scene({0, 0, 0});
  // A post at 180 degrees from a needle that turns about the vertical axis 20 mm out.
  s["joints"].push_back({{"name", "turn.joint"}, {"type", "revolute"}, {"parent", "chamber"}, {"child", "turner"},
                         {"axis", {0, 0, 1}}, {"origin", {{"xyz", {0, 0, 20}}}}, {"limits", {0, 360}}, {"step", 0.01},
                         {"home", 0}, {"wraps", true}});
  s["bodies"].push_back({{"name", "turner"}, {"shapes", json::array({shape("sphere", {{"radius", 1}}, {20, 0, 0})})}});
  add_body(s, "post", json::array({shape("box", {{"size", {2, 2, 10}}})}), "fixed", {1, 0, 0}, {-20, 0, 20});
  const CollisionWorld w(test::parse(s));
  const MotionLimit short_way = limit_motion(w, at(w, {{"turn.joint", 350}}), at(w, {{"turn.joint", 10}}));
  EXPECT_TRUE(short_way.reached);
  EXPECT_NEAR(value(w, short_way.q, "turn.joint"), 10, 1e-9);
  // 10 -> 175 turns the positive way and meets the post's face (y = 1) when the sphere's centre is
  // 2 mm off the x axis: 20 sin(theta) = 2.
  const MotionLimit blocked = limit_motion(w, at(w, {{"turn.joint", 10}}), at(w, {{"turn.joint", 175}}));
  EXPECT_FALSE(blocked.reached);
  EXPECT_NEAR(value(w, blocked.q, "turn.joint"), 180 - std::asin(0.1) / kDeg, 0.011);
  EXPECT_LE(value(w, blocked.q, "turn.joint"), 180 - std::asin(0.1) / kDeg);
}

TEST(MotionLimit, BadInputIsRefused) {
  const CollisionWorld w(test::parse(plate_and_needle()));
  const Configuration ok = at(w, {{"needle.joint", 3}});
  Configuration nan = ok;
  nan[0] = std::nan("");
  EXPECT_THROW(limit_motion(w, ok, nan), InvalidInput);
  EXPECT_THROW(limit_motion(w, nan, ok), InvalidInput);
  EXPECT_THROW(limit_motion(w, ok, at(w, {{"needle.joint", 11}})), InvalidInput);
  MotionOptions o;
  o.tolerance_mm = 0;
  EXPECT_THROW(limit_motion(w, ok, ok, o), InvalidInput);
}

// Points on a body's shapes (box corners, points on the rims of cylinders and cones), body frame.
std::vector<Eigen::Vector3d> sample_points(const Body& body) {
  std::vector<Eigen::Vector3d> points;
  for (const Shape& sh : body.shapes) {
    if (sh.type == ShapeType::Box) {
      const Eigen::Vector3d h = sh.size / 2;
      for (int c = 0; c < 8; ++c)
        points.push_back(sh.body_from_shape *
                         Eigen::Vector3d(c & 1 ? h.x() : -h.x(), c & 2 ? h.y() : -h.y(), c & 4 ? h.z() : -h.z()));
    } else {
      const double top = sh.type == ShapeType::Cone ? sh.radius_top : sh.radius;
      for (int c = 0; c < 8; ++c) {
        const double t = c * M_PI / 4;
        points.push_back(sh.body_from_shape * Eigen::Vector3d(sh.radius * std::cos(t), sh.radius * std::sin(t), -sh.height / 2));
        points.push_back(sh.body_from_shape * Eigen::Vector3d(top * std::cos(t), top * std::sin(t), sh.height / 2));
      }
    }
  }
  return points;
}

// The bound behind the advancement must hold: the distance between any point of one body and any
// point of the other changes no faster along the path than the bound, on random paths of the
// reference set-up (stage and manipulators moving at once).
TEST(MotionLimit, ApproachSpeedBoundHoldsOnTheReferenceScene) {
  const semtwin::Setup setup = load_setup(kReference);
  const CollisionWorld w(setup);
  const KinematicTree& k = w.kinematics();
  std::mt19937 rng(11);
  const std::vector<std::pair<std::string, std::string>> pairs = {
      {"left_probe", "marker"}, {"left_probe", "right_probe"}, {"left_probe", "column"},
      {"frame", "stage_z"},     {"marker", "bse_detector"},     {"right_forearm", "stage_rotation"}};
  double tightest = 0;  // largest observed rate / bound
  for (int trial = 0; trial < 30; ++trial) {
    Configuration from(k.dof()), to(k.dof());
    for (int i = 0; i < k.dof(); ++i) {
      std::uniform_real_distribution<double> u(k.joint(i).lower, k.joint(i).upper);
      from[i] = u(rng);
      to[i] = u(rng);
    }
    const Configuration delta = to - from;
    for (const auto& [na, nb] : pairs) {
      const int a = w.body_index(na), b = w.body_index(nb);
      const double bound = approach_speed_bound(w, a, b, from, delta);
      const auto pa = sample_points(*setup.find_body(na)), pb = sample_points(*setup.find_body(nb));
      for (double s0 : {0.0, 0.3, 0.77}) {
        const double ds = 1e-7;
        const auto p0 = k.chamber_from_bodies(from + s0 * delta), p1 = k.chamber_from_bodies(from + (s0 + ds) * delta);
        for (const Eigen::Vector3d& x : pa)
          for (const Eigen::Vector3d& y : pb) {
            const double rate = std::abs((p1[a] * x - p1[b] * y).norm() - (p0[a] * x - p0[b] * y).norm()) / ds;
            EXPECT_LE(rate, bound * (1 + 1e-5) + 1e-6) << na << " " << nb << " trial " << trial;
            tightest = std::max(tightest, rate / bound);
          }
      }
    }
  }
  EXPECT_GT(tightest, 0.3);  // the bound is not uselessly loose either
}

// Random moves of every joint at once from collision-free starts: no configuration on the way to the
// limiter's result collides (checked densely), and a stopped move is stopped at contact.
TEST(ReferenceMotion, RandomMovesNeverPassThroughAnything) {
  const CollisionWorld w(load_setup(kReference));
  const KinematicTree& k = w.kinematics();
  std::mt19937 rng(3);
  int tried = 0, stopped = 0;
  MotionOptions o;
  o.quantise = false;
  while (tried < 12) {
    Configuration from(k.dof()), to(k.dof());
    for (int i = 0; i < k.dof(); ++i) {
      std::uniform_real_distribution<double> u(k.joint(i).lower, k.joint(i).upper);
      from[i] = u(rng);
      to[i] = u(rng);
    }
    if (!w.colliding_pairs(w.pose(from)).empty()) continue;
    ++tried;
    const MotionLimit r = limit_motion(w, from, to, o);
    for (int i = 0; i <= 1000; ++i) {
      const double s = r.fraction * i / 1000;
      Configuration q = from + s * (to - from);
      for (int j = 0; j < k.dof(); ++j)
        if (k.joint(j).wraps) {  // the short way round, as the limiter goes
          double d = std::fmod(to[j] - from[j], 360.0);
          if (d > 180) d -= 360;
          if (d < -180) d += 360;
          q[j] = from[j] + s * d;
        }
      const auto hits = w.colliding_pairs(w.pose(k.wrapped(q)));
      std::string names;
      for (const PairDistance& d : hits) names += d.body_a + "-" + d.body_b + " ";
      ASSERT_TRUE(hits.empty()) << "path " << tried << " at s = " << s << " of " << r.fraction << ": " << names
                                << (r.reached ? "reached" : "stopped by " + w.body_names()[r.stopped_a] + "-" + w.body_names()[r.stopped_b])
                                << "\nfrom " << from.transpose() << "\nto   " << to.transpose();
    }
    if (!r.reached) {
      ++stopped;
      EXPECT_LE(r.distance_mm, o.tolerance_mm + 1e-9);
      EXPECT_FALSE(r.exhausted);
    }
  }
  EXPECT_GT(stopped, 3);  // most random moves in a crowded chamber hit something
}

TEST(ReferenceMotion, ProbeLoweredOntoTheMarkerStopsAtContact) {
  const CollisionWorld w(load_setup(kReference));
  // From a lifted probe over a gap between cubes (left.c = 5), left.b tips it down towards the plate.
  const Configuration from = at(w, {{"left.b", -3}, {"left.c", 5}, {"right.b", -3}});
  const Configuration to = at(w, {{"left.b", 20}, {"left.c", 5}, {"right.b", -3}});
  const MotionLimit r = limit_motion(w, from, to);
  ASSERT_FALSE(r.reached);
  EXPECT_EQ(w.body_names()[r.stopped_a], "marker");
  EXPECT_EQ(w.body_names()[r.stopped_b], "left_probe");
  const CollisionWorld::State st = w.pose(r.q);
  EXPECT_TRUE(w.colliding_pairs(st).empty());
  const double gap = w.distance(w.body_index("left_probe"), w.body_index("marker"), st).distance_mm;
  EXPECT_LT(gap, 0.01);
  EXPECT_GT(value(w, r.q, "left.b"), 3);  // it went down from -3 (into contact between 3 and 4 degrees)
  EXPECT_LT(value(w, r.q, "left.b"), 4);

  // The same push with left.c, reaching across the cubes at b = 3.5: the probe meets a cube's side.
  const MotionLimit c = limit_motion(w, at(w, {{"left.b", 3.5}, {"left.c", 0}, {"right.b", -3}}),
                                     at(w, {{"left.b", 3.5}, {"left.c", 12}, {"right.b", -3}}));
  EXPECT_FALSE(c.reached);
  EXPECT_EQ(w.body_names()[c.stopped_b], "left_probe");
  EXPECT_TRUE(w.colliding_pairs(w.pose(c.q)).empty());
}

TEST(ReferenceMotion, TiltingAtMinimumWorkingDistanceStopsBeforeTheDetector) {
  const CollisionWorld w(load_setup(kReference));
  const Configuration from = at(w, {{"stage.z", 10}, {"left.b", -3}, {"right.b", -3}});
  const Configuration to = at(w, {{"stage.z", 3}, {"stage.tilt", 40}, {"left.b", -3}, {"right.b", -3}});
  ASSERT_TRUE(w.colliding_pairs(w.pose(from)).empty());
  const MotionLimit r = limit_motion(w, from, to);
  ASSERT_FALSE(r.reached);
  EXPECT_GT(r.fraction, 0);
  EXPECT_TRUE(w.colliding_pairs(w.pose(r.q)).empty());
  const std::string a = w.body_names()[r.stopped_a], b = w.body_names()[r.stopped_b];
  EXPECT_TRUE(a == "column" || a == "bse_detector") << a << " " << b;
}

}  // namespace
}  // namespace semtwin
