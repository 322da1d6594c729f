// Distance between two convex solids given by support functions (Gilbert-Johnson-Keerthi), for the
// shapes FCL 0.7 does not handle well: truncated cones, whose support is exact here (the farther of
// two rim points), so no polygon stands in for the circle. Boxes, spheres, cylinders and cones are
// supported too, so that every pair with a truncated cone goes through the same code.
#pragma once

#include <Eigen/Geometry>

namespace semtwin {

// A convex solid in its own frame, placed by chamber_from_solid. Cylinders, cones and truncated
// cones run along z, centred: radius r0 at z = -half_height, r1 at +half_height.
struct ConvexSolid {
  enum class Kind { Box, Sphere, Frustum };
  Kind kind = Kind::Box;
  Eigen::Vector3d half_size = Eigen::Vector3d::Zero();  // box
  double radius = 0;                                     // sphere
  double r0 = 0, r1 = 0, half_height = 0;                // frustum
  Eigen::Isometry3d chamber_from_solid = Eigen::Isometry3d::Identity();

  // The solid's farthest point in direction d (chamber frame in and out).
  Eigen::Vector3d support(const Eigen::Vector3d& d) const;
  Eigen::Vector3d centre() const { return chamber_from_solid.translation(); }
};

struct GjkResult {
  bool intersecting = false;
  double distance = 0;  // |point_a - point_b|, 0 when intersecting
  double lower_bound = 0;  // a guaranteed lower bound of the true distance (<= distance)
  Eigen::Vector3d point_a = Eigen::Vector3d::Zero(), point_b = Eigen::Vector3d::Zero();
  int iterations = 0;
};

// Stops when the distance is known to within `tolerance` (mm): distance - lower_bound <= tolerance.
GjkResult gjk_distance(const ConvexSolid& a, const ConvexSolid& b, double tolerance = 1e-9, int max_iterations = 200);

}  // namespace semtwin
