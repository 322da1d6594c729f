#include "mapping/marker_pose.hpp"

#include "core/error.hpp"
#include "geometry/estimate_pose.hpp"

namespace semtwin::mapping {

PosePoints pose_points(const std::vector<Correspondence>& list, const std::vector<Feature>& features,
                       const std::vector<int>& indices) {
  PosePoints p;
  p.object.resize(3, indices.size());
  p.image.resize(2, indices.size());
  for (std::size_t k = 0; k < indices.size(); ++k) {
    const Correspondence& c = list[indices[k]];
    p.object.col(k) = c.marker_xyz;
    p.image.col(k) = Eigen::Vector2d(features[c.feature].x, features[c.feature].y);
  }
  return p;
}

MarkerPose estimate_marker_pose(std::vector<Correspondence>& list, const std::vector<Feature>& features,
                                const std::vector<int>& kept, const std::vector<int>& best_plane,
                                const geometry::Camera& camera, const std::optional<geometry::Pose>& prior,
                                double inlier_threshold_px, int min_inliers) {
  MarkerPose out;
  const PosePoints seed = pose_points(list, features, best_plane.size() >= 4 ? best_plane : kept);
  geometry::EstimatePoseOptions options;
  options.max_rms_px = 1e9;  // judged below, on all planes
  const geometry::PoseEstimate first = geometry::estimate_pose(seed.object, seed.image, camera, options, prior);
  if (first.status != geometry::PoseStatus::ok) {
    out.message = std::string("no pose: ") + geometry::to_string(first.status) +
                  (first.message.empty() ? "" : " (" + first.message + ")");
    return out;
  }
  try {
    const PosePoints all = pose_points(list, features, kept);
    geometry::RefineOptions robust;
    robust.loss = geometry::Loss::huber;
    robust.loss_scale_px = inlier_threshold_px / 2;
    const geometry::RefinedPose rough = geometry::refine_pose(all.object, all.image, camera, first.pose, robust);
    for (std::size_t k = 0; k < kept.size(); ++k) {
      if (rough.errors_px[static_cast<Eigen::Index>(k)] < inlier_threshold_px) out.inliers.push_back(kept[k]);
      else list[kept[k]].dropped = Dropped::reprojection;
    }
    if (static_cast<int>(out.inliers.size()) < min_inliers) {
      out.message = "only " + std::to_string(out.inliers.size()) + " points agree with the marker's pose";
      return out;
    }
    out.points = pose_points(list, features, out.inliers);
    out.refined = geometry::refine_pose(out.points.object, out.points.image, camera, rough.pose);
  } catch (const InvalidInput& e) {
    out.message = std::string("pose refinement failed: ") + e.what();
    return out;
  }
  out.ok = true;
  return out;
}

}  // namespace semtwin::mapping
