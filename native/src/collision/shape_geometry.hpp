// One solid of a body as FCL geometry (internal to the collision area: only .cpp files include it).
// Boxes, spheres, cylinders and cones with a point top are FCL's exact primitives; a truncated cone
// (radius_top > 0) is the triangle mesh of a prism of many sides circumscribing it, so it is never
// smaller than the true solid and larger by at most the requested tolerance; mesh files are triangle
// soups. Meshes sit in a bounding-volume hierarchy and are surfaces: a solid wholly inside one
// without touching its surface is not a collision (motion limiting never lets a body get there).
#pragma once

#include <fcl/geometry/collision_geometry.h>

#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "setup/setup.hpp"

namespace semtwin {

struct ShapeGeometry {
  std::shared_ptr<fcl::CollisionGeometry<double>> geometry;
  Eigen::Isometry3d body_from_shape = Eigen::Isometry3d::Identity();
  ShapeType type = ShapeType::Box;
  bool is_mesh = false;           // mesh files and truncated cones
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
