#include "collision/shape_geometry.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace semtwin {
namespace {

TEST(ShapeGeometry, CircumscribingPolygonsStayWithinTheTolerance) {
  for (double r : {0.005, 0.25, 6.0, 35.0})
    for (double tol : {0.0005, 0.002, 0.01}) {
      const int n = circumscribing_sides(r, tol);
      EXPECT_GE(n, 32);
      EXPECT_LE(r * (1 / std::cos(M_PI / n) - 1), tol * (1 + 1e-12)) << r << " " << tol;
      if (n > 32) EXPECT_GT(r * (1 / std::cos(M_PI / (n - 1)) - 1), tol) << "not the fewest sides";
    }
}

TEST(ShapeGeometry, PrimitivesAndTruncatedCones) {
  Shape cone;
  cone.type = ShapeType::Cone;
  cone.radius = 6;
  cone.radius_top = 35;
  cone.height = 30;
  const ShapeGeometry g = make_shape_geometry(cone, 0.002);
  ASSERT_GT(g.polygon_sides, 32);
  EXPECT_TRUE(g.frustum && g.bvh && !g.is_mesh);
  // Every edge of each ring touches its circle at its middle: the prism holds the true solid.
  const auto& v = g.vertices;
  ASSERT_EQ(v.size(), 2u * g.polygon_sides);
  for (int k = 0; k < g.polygon_sides; ++k) {
    const auto& p = v[k];
    const auto& q = v[(k + 1) % g.polygon_sides];
    EXPECT_NEAR((0.5 * (p + q)).head<2>().norm(), 6.0, 1e-9);
    EXPECT_NEAR(p.z(), -15.0, 1e-12);
    EXPECT_NEAR(v[g.polygon_sides + k].head<2>().norm(), 35.0 / std::cos(M_PI / g.polygon_sides), 1e-9);
  }
  EXPECT_GE(g.bounding_radius, std::hypot(35.0, 15.0));

  Shape point_cone = cone;
  point_cone.radius_top = 0;
  EXPECT_EQ(make_shape_geometry(point_cone, 0.002).polygon_sides, 0);  // FCL's exact cone
  Shape box;
  box.size = {2, 3, 6};
  EXPECT_DOUBLE_EQ(make_shape_geometry(box, 0.002).bounding_radius, 3.5);
}

}  // namespace
}  // namespace semtwin
