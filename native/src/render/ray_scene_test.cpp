#include "render/ray_scene.hpp"

#include <gtest/gtest.h>

namespace semtwin::render {
namespace {

Setup one_body(const Shape& shape) {
  Setup s;
  Body b;
  b.name = "chamber";
  b.shapes.push_back(shape);
  s.bodies.push_back(b);
  return s;
}

RayScene scene_of(const Shape& shape, const Eigen::Isometry3d& pose = Eigen::Isometry3d::Identity()) {
  return RayScene(one_body(shape), {pose});
}

TEST(RayScene, MeetsABoxOnTheFaceTheRayEnters) {
  Shape box;
  box.size = {2, 4, 6};
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(0, 0, 10);
  const RayScene scene = scene_of(box, pose);
  const auto hit = scene.first_hit({0.5, 0.5, 0}, {0, 0, 1}, 100);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 7.0, 1e-12);
  EXPECT_NEAR((hit->normal - Eigen::Vector3d(0, 0, -1)).norm(), 0, 1e-12);
  EXPECT_FALSE(scene.first_hit({1.5, 0, 0}, {0, 0, 1}, 100));  // beside it
  EXPECT_FALSE(scene.first_hit({0, 0, 0}, {0, 0, 1}, 6.9));    // not that far
}

TEST(RayScene, MeetsACylinderOnItsSideAndItsCaps) {
  Shape c;
  c.type = ShapeType::Cylinder;
  c.radius = 2;
  c.height = 4;
  const RayScene scene = scene_of(c);
  const auto side = scene.first_hit({-10, 0, 0.5}, {1, 0, 0}, 100);
  ASSERT_TRUE(side);
  EXPECT_NEAR(side->distance, 8.0, 1e-12);
  EXPECT_NEAR((side->normal - Eigen::Vector3d(-1, 0, 0)).norm(), 0, 1e-12);
  const auto cap = scene.first_hit({1, 1, 10}, {0, 0, -1}, 100);
  ASSERT_TRUE(cap);
  EXPECT_NEAR(cap->distance, 8.0, 1e-12);
  EXPECT_NEAR(cap->normal.z(), 1.0, 1e-12);
  EXPECT_FALSE(scene.first_hit({1.9, 1.9, 10}, {0, 0, -1}, 100));  // outside the circle, inside its square
}

TEST(RayScene, MeetsAConeWhereItsRadiusReaches) {
  Shape c;
  c.type = ShapeType::Cone;
  c.radius = 2;  // at z = -2
  c.radius_top = 0;
  c.height = 4;
  const RayScene scene = scene_of(c);
  // At z = 0 the radius is 1: a ray along x at that height meets the side at x = -1.
  const auto side = scene.first_hit({-10, 0, 0}, {1, 0, 0}, 100);
  ASSERT_TRUE(side);
  EXPECT_NEAR(side->distance, 9.0, 1e-12);
  // The side's normal leans up by the cone's half-angle (slope 1/2).
  EXPECT_NEAR(side->normal.z(), 1 / std::sqrt(5.0), 1e-9);
  const auto narrow = scene.first_hit({-10, 0, 1.5}, {1, 0, 0}, 100);  // radius 0.25 there
  ASSERT_TRUE(narrow);
  EXPECT_NEAR(narrow->distance, 9.75, 1e-12);
  const auto bottom = scene.first_hit({0.5, 0, -10}, {0, 0, 1}, 100);
  ASSERT_TRUE(bottom);
  EXPECT_NEAR(bottom->distance, 8.0, 1e-12);
}

TEST(RayScene, MeetsASphereAndBlocksShadowRaysThroughIt) {
  Shape s;
  s.type = ShapeType::Sphere;
  s.radius = 1;
  const RayScene scene = scene_of(s);
  const auto hit = scene.first_hit({0, 0, -5}, {0, 0, 1}, 100);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 4.0, 1e-12);
  EXPECT_TRUE(scene.blocked({0, 0, -5}, {0, 0, 1}, 10));
  EXPECT_FALSE(scene.blocked({0, 0, -5}, {0, 0, 1}, 3.9));
  // A shadow ray leaving the surface outwards is not blocked by the surface itself.
  EXPECT_FALSE(scene.blocked(hit->point + 1e-6 * hit->normal, {0, 0, -1}, 10));
}

TEST(RayScene, KeepsOnlyTheSolidsARestrictionAccepts) {
  Shape box;
  semtwin::Setup s = one_body(box);
  s.bodies[0].shapes.push_back(box);
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(50, 0, 0);
  s.bodies[0].shapes[1].body_from_shape = far;
  const RayScene scene(s, {Eigen::Isometry3d::Identity()});
  EXPECT_EQ(scene.size(), 2u);
  const RayScene near = scene.restricted([](const Eigen::Vector3d& c, double) { return c.x() < 10; });
  EXPECT_EQ(near.size(), 1u);
  EXPECT_FALSE(near.first_hit({50, 0, -5}, {0, 0, 1}, 100));
  EXPECT_TRUE(scene.first_hit({50, 0, -5}, {0, 0, 1}, 100));
}

TEST(RayScene, WithinKeepsWhatIsInReachByTheSolidsOwnExtentNotItsBoundingSphere) {
  // Two long walls (bounding spheres of 212 mm), one 100 mm off, one turned with its face 37.5 mm
  // off, and a cone whose wider end comes within 4 mm.
  Shape wall;
  wall.size = {5, 300, 300};
  Shape cone;
  cone.type = ShapeType::Cone;
  cone.radius = 2;
  cone.radius_top = 6;
  cone.height = 4;
  semtwin::Setup s;
  for (const Shape& shape : {wall, wall, cone}) {
    Body b;
    b.name = "body" + std::to_string(s.bodies.size());
    b.shapes.push_back(shape);
    s.bodies.push_back(b);
  }
  const Eigen::Isometry3d far_wall(Eigen::Translation3d(100, 0, 0));
  const Eigen::Isometry3d near_wall = Eigen::Translation3d(0, 0, 40) * Eigen::AngleAxisd(0.5 * M_PI, Eigen::Vector3d::UnitY());
  const Eigen::Isometry3d cone_pose(Eigen::Translation3d(0, 10, 0));
  const RayScene scene(s, {far_wall, near_wall, cone_pose});
  const RayScene near = scene.within(Eigen::Vector3d::Zero(), 50);
  EXPECT_EQ(scene.size(), 3u);
  EXPECT_EQ(near.size(), 2u);
  EXPECT_EQ(scene.within(Eigen::Vector3d::Zero(), 4.01).size(), 1u);
  EXPECT_EQ(scene.within(Eigen::Vector3d::Zero(), 3.99).size(), 0u);
  // What rays from the point meet within the reach is the same in both.
  for (const Eigen::Vector3d d : {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(1, 0, 0)}) {
    const auto all = scene.first_hit(Eigen::Vector3d::Zero(), d, 50), kept = near.first_hit(Eigen::Vector3d::Zero(), d, 50);
    ASSERT_EQ(all.has_value(), kept.has_value());
    if (all) EXPECT_EQ(all->distance, kept->distance);
  }
  EXPECT_TRUE(near.first_hit(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 1), 50));  // the turned wall
}

}  // namespace
}  // namespace semtwin::render
