#include "collision/gjk.hpp"

#include <gtest/gtest.h>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/distance.h>

#include <cmath>
#include <random>

#include "collision/shape_geometry.hpp"

namespace semtwin {
namespace {

constexpr double kDeg = M_PI / 180;

ConvexSolid box(const Eigen::Vector3d& size, const Eigen::Isometry3d& pose = Eigen::Isometry3d::Identity()) {
  ConvexSolid s;
  s.kind = ConvexSolid::Kind::Box;
  s.half_size = size / 2;
  s.chamber_from_solid = pose;
  return s;
}

ConvexSolid sphere(double r, const Eigen::Vector3d& centre) {
  ConvexSolid s;
  s.kind = ConvexSolid::Kind::Sphere;
  s.radius = r;
  s.chamber_from_solid = Eigen::Translation3d(centre) * Eigen::Isometry3d::Identity();
  return s;
}

ConvexSolid frustum(double r0, double r1, double h, const Eigen::Isometry3d& pose = Eigen::Isometry3d::Identity()) {
  ConvexSolid s;
  s.kind = ConvexSolid::Kind::Frustum;
  s.r0 = r0;
  s.r1 = r1;
  s.half_height = h / 2;
  s.chamber_from_solid = pose;
  return s;
}

Eigen::Isometry3d pose(const Eigen::Vector3d& t, double angle = 0, const Eigen::Vector3d& axis = Eigen::Vector3d::UnitZ()) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  p.translation() = t;
  return p;
}

// Distance in the (radius, z) half-plane from (rho, z) to the trapezoid of a truncated cone.
double point_to_frustum(double rho, double z, double r0, double r1, double hz) {
  auto seg = [](Eigen::Vector2d p, Eigen::Vector2d a, Eigen::Vector2d b) {
    const Eigen::Vector2d ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    return (p - (a + t * ab)).norm();
  };
  const Eigen::Vector2d p(rho, z);
  const double edge = r0 + (r1 - r0) * (z + hz) / (2 * hz);
  if (std::abs(z) <= hz && rho <= edge) return 0;
  return std::min({seg(p, {0, -hz}, {r0, -hz}), seg(p, {0, hz}, {r1, hz}), seg(p, {r0, -hz}, {r1, hz})});
}

TEST(Gjk, SpheresAndWitnessPoints) {
  const GjkResult r = gjk_distance(sphere(2, {3, 4, 12}), sphere(1.5, {0, 0, 0}));
  EXPECT_FALSE(r.intersecting);
  EXPECT_NEAR(r.distance, 9.5, 1e-9);
  EXPECT_NEAR((r.point_a - Eigen::Vector3d(3, 4, 12) * (11.0 / 13)).norm(), 0, 1e-7);
  EXPECT_NEAR((r.point_b - Eigen::Vector3d(3, 4, 12) * (1.5 / 13)).norm(), 0, 1e-7);
  EXPECT_LE(r.lower_bound, r.distance);
  EXPECT_GT(r.lower_bound, r.distance - 1e-8);
  EXPECT_TRUE(gjk_distance(sphere(2, {3, 0, 0}), sphere(1.5, {0, 0, 0})).intersecting);
}

TEST(Gjk, BoxesFaceEdgeAndCorner) {
  // FCL 0.7's libccd solver gets the first one wrong (3.162).
  EXPECT_NEAR(gjk_distance(box({1, 1, 1}, pose({0, 4, 0})), box({1, 1, 1})).distance, 3.0, 1e-9);
  EXPECT_NEAR(gjk_distance(box({2, 2, 2}, pose({3, 3, 0})), box({2, 2, 2})).distance, std::sqrt(2.0), 1e-9);
  for (double deg : {0.0, 17.0, 45.0, 90.0, 133.0}) {
    const double t = deg * kDeg;
    const GjkResult r = gjk_distance(box({2, 4, 6}, pose({0, 0, 0}, t)), box({2, 20, 20}, pose({8, 0, 0})));
    EXPECT_NEAR(r.distance, 7 - (std::abs(std::cos(t)) + 2 * std::abs(std::sin(t))), 1e-9) << deg;
    EXPECT_NEAR(r.point_b.x(), 7, 1e-9);
    EXPECT_NEAR((r.point_a - r.point_b).norm(), r.distance, 1e-12);
  }
  EXPECT_TRUE(gjk_distance(box({2, 2, 2}, pose({1.5, 0.5, 0.2}, 0.3)), box({2, 2, 2})).intersecting);
}

TEST(Gjk, CylindersAndConesAsFrustums) {
  // A cylinder (r0 = r1) tilted over a floor: lowest point 10 - (2 cos a + sin a).
  for (double deg : {0.0, 20.0, 60.0, 90.0}) {
    const double t = deg * kDeg;
    const GjkResult r = gjk_distance(frustum(1, 1, 4, pose({30, 0, 10}, t, Eigen::Vector3d::UnitY())),
                                     box({200, 200, 2}, pose({0, 0, -1})));
    EXPECT_NEAR(r.distance, 10 - (2 * std::cos(t) + std::sin(t)), 1e-7) << deg;
  }
  // A cone (r1 = 0) with its point 5 mm above the floor.
  const GjkResult cone = gjk_distance(frustum(1, 0, 4, pose({-30, 0, 7}, M_PI, Eigen::Vector3d::UnitX())),
                                      box({200, 200, 2}, pose({0, 0, -1})));
  EXPECT_NEAR(cone.distance, 5, 1e-9);
  EXPECT_NEAR((cone.point_a - Eigen::Vector3d(-30, 0, 5)).norm(), 0, 1e-6);
}

TEST(Gjk, TruncatedConeAgainstPointsMatchesTheClosedForm) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  const double r0 = 6, r1 = 35, hz = 15;  // the reference column's cone
  const Eigen::Isometry3d at = pose({1, -2, 15}, 0.4, Eigen::Vector3d(1, 1, 0));
  int outside = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d local(40 * u(rng), 40 * u(rng), 25 * u(rng));
    const double expected = point_to_frustum(std::hypot(local.x(), local.y()), local.z(), r0, r1, hz);
    const GjkResult r = gjk_distance(sphere(0, at * local), frustum(r0, r1, 2 * hz, at));
    EXPECT_EQ(r.intersecting, expected == 0) << local.transpose();
    EXPECT_NEAR(r.distance, expected, 1e-6) << local.transpose();
    if (expected > 0) {
      ++outside;
      EXPECT_NEAR((r.point_a - at * local).norm(), 0, 1e-12);
      const Eigen::Vector3d q = at.inverse() * r.point_b;  // on the solid's surface
      EXPECT_NEAR(point_to_frustum(std::hypot(q.x(), q.y()), q.z(), r0, r1, hz), 0, 1e-6);
      EXPECT_LE(r.lower_bound, r.distance + 1e-15);
    }
  }
  EXPECT_GT(outside, 500);
  // Beside a wall: the bottom rim, exactly (no polygon in between).
  EXPECT_NEAR(gjk_distance(frustum(1, 0.5, 2, pose({0, 0, 5})), box({2, 10, 10}, pose({4, 0, 6}))).distance, 2.0, 1e-9);
}

// Against FCL's own solver on random boxes, spheres and cylinders (where it is right, see above).
TEST(Gjk, AgreesWithFclOnPrimitives) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1, 1);
  fcl::DistanceRequest<double> request(true);
  request.gjk_solver_type = fcl::GST_INDEP;
  request.distance_tolerance = 1e-10;
  int compared = 0;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Isometry3d pa = pose({5 * u(rng), 5 * u(rng), 5 * u(rng)}, 3 * u(rng), {u(rng), u(rng), u(rng) + 1.5});
    const Eigen::Isometry3d pb = pose({5 * u(rng), 5 * u(rng), 5 * u(rng)}, 3 * u(rng), {u(rng) + 1.5, u(rng), u(rng)});
    const Eigen::Vector3d size(1 + u(rng) * 0.5, 2 + u(rng), 0.5 + u(rng) * 0.3);
    const int kind = i % 3;
    ConvexSolid a = box(size, pa), b;
    std::shared_ptr<fcl::CollisionGeometry<double>> fa = std::make_shared<fcl::Box<double>>(size.x(), size.y(), size.z()), fb;
    if (kind == 0) {
      b = box(size.reverse(), pb);
      fb = std::make_shared<fcl::Box<double>>(size.z(), size.y(), size.x());
    } else if (kind == 1) {
      b = frustum(0.7, 0.7, 3, pb);
      fb = std::make_shared<fcl::Cylinder<double>>(0.7, 3);
    } else {
      b = sphere(0.9, pb.translation());
      fb = std::make_shared<fcl::Sphere<double>>(0.9);
    }
    fcl::DistanceResult<double> result;
    fcl::distance(fa.get(), fcl::Transform3<double>(pa.matrix()), fb.get(), fcl::Transform3<double>(pb.matrix()), request, result);
    const GjkResult r = gjk_distance(a, b);
    if (result.min_distance <= 0) {
      EXPECT_TRUE(r.intersecting) << i;
      continue;
    }
    ++compared;
    EXPECT_FALSE(r.intersecting) << i;
    EXPECT_NEAR(r.distance, result.min_distance, 1e-6) << i << " kind " << kind;
  }
  EXPECT_GT(compared, 100);
}

// Truncated cones against boxes, checked independently: FCL's distance from the box to a
// circumscribing prism mesh of ~300 sides (its triangle tests) must be at most the exact distance and
// short of it by at most the prism's tolerance.
TEST(Gjk, TruncatedConesAgainstBoxesAgreeWithAFinePrism) {
  Shape cone;
  cone.type = ShapeType::Cone;
  cone.radius = 2;
  cone.radius_top = 0.3;
  cone.height = 5;
  const double tolerance = 1e-4;
  const ShapeGeometry prism = make_shape_geometry(cone, tolerance);
  ASSERT_TRUE(prism.bvh);
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1, 1);
  fcl::DistanceRequest<double> request(true);
  request.gjk_solver_type = fcl::GST_INDEP;
  int apart = 0;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Isometry3d pc = pose({0, 0, 0}, 3 * u(rng), {u(rng), u(rng), u(rng) + 1.2});
    const Eigen::Isometry3d pb = pose({5 * u(rng), 5 * u(rng), 5 * u(rng)}, 3 * u(rng), {u(rng) + 1.2, u(rng), u(rng)});
    const Eigen::Vector3d size(2 + u(rng), 1 + 0.5 * u(rng), 3 + u(rng));
    const GjkResult r = gjk_distance(frustum(2, 0.3, 5, pc), box(size, pb));
    const fcl::Box<double> b(size.x(), size.y(), size.z());
    fcl::DistanceResult<double> result;
    fcl::distance(prism.geometry.get(), fcl::Transform3<double>(pc.matrix()), &b, fcl::Transform3<double>(pb.matrix()),
                  request, result);
    const double mesh = std::max(0.0, result.min_distance);
    if (r.intersecting) {
      EXPECT_LE(mesh, 1e-9) << i;  // the prism holds the solid: it collides too (or touches)
      continue;
    }
    ++apart;
    EXPECT_LE(mesh, r.distance + 1e-7) << i;
    EXPECT_GE(mesh, r.distance - tolerance - 1e-7) << i;
  }
  EXPECT_GT(apart, 100);
}

}  // namespace
}  // namespace semtwin
