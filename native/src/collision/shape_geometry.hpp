// One solid of a body as collision geometry (internal to the collision area: only .cpp files include
// it). Boxes, spheres, cylinders and cones with a point top are FCL's exact primitives; every
// primitive is also a ConvexSolid for semtwin's own GJK, which is what pairs with a truncated cone
// use (exact: FCL has no such primitive, and FCL 0.7's GJK misses collisions of a polytope standing
// in for one, see the tests). Against a mesh file, a truncated cone is the triangle mesh of a prism
// circumscribing it (larger by at most the tolerance). Meshes sit in a bounding-volume hierarchy and
// are surfaces: a solid wholly inside a mesh without touching its surface is not a collision
// (motion limiting never lets a body get there).
#pragma once

#include <fcl/geometry/collision_geometry.h>

#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "collision/gjk.hpp"
#include "setup/setup.hpp"

namespace semtwin {

struct ShapeGeometry {
  std::shared_ptr<fcl::CollisionGeometry<double>> geometry;
  Eigen::Isometry3d body_from_shape = Eigen::Isometry3d::Identity();
  ShapeType type = ShapeType::Box;
  bool is_mesh = false;   // a mesh file
  bool bvh = false;       // `geometry` is a triangle mesh: mesh files, and truncated cones' prisms
  bool frustum = false;   // a truncated cone: measured against primitives with `solid`
  ConvexSolid solid;      // primitives, in the shape's frame
  double sphere_radius = 0;      // sphere only
  double bounding_radius = 0;    // of every point of the solid about the shape's origin, mm
  Eigen::AlignedBox3d local_box;  // in the shape's frame
  int polygon_sides = 0;          // truncated cone only: sides of the circumscribing prism
  std::vector<Eigen::Vector3d> vertices;  // truncated cone only: the prism's corners, shape frame
};

// Throws InvalidInput (from the mesh loader) if a mesh cannot be read.
ShapeGeometry make_shape_geometry(const Shape& shape, double frustum_tolerance_mm);

// Number of sides of a regular polygon circumscribing a circle of `radius` whose corners stand out
// by at most `tolerance`: r (1 / cos(pi / n) - 1) <= tolerance; at least 32.
int circumscribing_sides(double radius, double tolerance);

}  // namespace semtwin
