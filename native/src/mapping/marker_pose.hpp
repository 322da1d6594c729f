// The marker's pose from its filtered correspondences: coplanar POSIT on the best-supported plane
// (estimate_pose), a robust (Huber) refinement on every marker plane, the points it leaves more than
// `inlier_threshold_px` off dropped (Dropped::reprojection), and a plain refinement on the rest.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "features/feature.hpp"
#include "geometry/camera.hpp"
#include "geometry/pose.hpp"
#include "geometry/refine_pose.hpp"
#include "mapping/correspondences.hpp"

namespace semtwin::mapping {

// Marker points (mm) and where the frame shows them (pixels as measured).
struct PosePoints {
  Eigen::Matrix3Xd object;
  Eigen::Matrix2Xd image;
};

// The columns of `indices` (into `list`), with each correspondence's frame pixel.
PosePoints pose_points(const std::vector<Correspondence>& list, const std::vector<Feature>& features,
                       const std::vector<int>& indices);

struct MarkerPose {
  bool ok = false;
  std::string message;          // why not, when !ok
  geometry::RefinedPose refined;
  std::vector<int> inliers;     // into the correspondence list
  PosePoints points;            // the inliers'
};

// `kept` are the correspondences the filters left, `best_plane` those of the plane with the most
// (used for POSIT when it has 4 or more), `prior` the predicted pose, if any. Marks the outliers of
// the robust refinement in `list`. Fails (ok false, a message) with fewer than `min_inliers` left,
// or when the pose cannot be estimated or refined.
MarkerPose estimate_marker_pose(std::vector<Correspondence>& list, const std::vector<Feature>& features,
                                const std::vector<int>& kept, const std::vector<int>& best_plane,
                                const geometry::Camera& camera, const std::optional<geometry::Pose>& prior,
                                double inlier_threshold_px, int min_inliers);

}  // namespace semtwin::mapping
