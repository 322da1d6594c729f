#include "mapping/corner_refinement.hpp"

#include <algorithm>

#include "core/error.hpp"

namespace semtwin::mapping {

namespace {

Eigen::Vector2d project(const geometry::Camera& camera, const geometry::Pose& camera_from_marker,
                        const Eigen::Vector3d& p) {
  const Eigen::Vector3d x = camera_from_marker * p;
  return camera.pixel(Eigen::Vector2d(x.x() / x.z(), x.y() / x.z()));
}

// The corners seen both in the map's render and from `pose`, aligned between the two images.
PosePoints aligned_corners(const ReferenceMap& map, const GrayImage& frame, const geometry::Camera& camera,
                           const std::vector<Eigen::Vector3d>& in_map, const std::vector<Eigen::Vector3d>& now_seen,
                           const geometry::Pose& pose, const PatchAlignmentOptions& options) {
  std::vector<Eigen::Vector3d> obj;
  std::vector<Eigen::Vector2d> img;
  for (const Eigen::Vector3d& c : now_seen) {
    if (std::none_of(in_map.begin(), in_map.end(), [&](const Eigen::Vector3d& m) { return (m - c).norm() < 1e-9; }))
      continue;
    const PatchAlignment a = align_patch(map.image, project(camera, map.camera_from_marker, c), frame,
                                         project(camera, pose, c), options);
    if (!a.ok) continue;
    obj.push_back(c);
    img.push_back(a.target_px);
  }
  PosePoints p;
  p.object.resize(3, obj.size());
  p.image.resize(2, obj.size());
  for (std::size_t k = 0; k < obj.size(); ++k) p.object.col(k) = obj[k], p.image.col(k) = img[k];
  return p;
}

}  // namespace

CornerRefinement refine_on_corners(const ReferenceMap& map, const GrayImage& frame, const MarkerModel& marker,
                                   const geometry::Camera& camera, const geometry::RefinedPose& start,
                                   const CornerRefinementOptions& options) {
  CornerRefinement out;
  out.refined = start;
  if (options.passes <= 0 || map.image.empty()) return out;
  const std::vector<Eigen::Vector3d> in_map = marker.visible_corners(camera, map.camera_from_marker);
  for (int pass = 0; pass < options.passes; ++pass) {
    const PosePoints found = aligned_corners(map, frame, camera, in_map, marker.visible_corners(camera, out.refined.pose),
                                             out.refined.pose, options.alignment);
    if (found.object.cols() < options.min_corners) break;
    try {
      geometry::RefineOptions robust;
      robust.loss = geometry::Loss::huber;
      robust.loss_scale_px = options.inlier_px / 2;
      const geometry::RefinedPose rough = geometry::refine_pose(found.object, found.image, camera, out.refined.pose, robust);
      std::vector<int> keep;
      for (Eigen::Index k = 0; k < found.object.cols(); ++k)
        if (rough.errors_px[k] < options.inlier_px) keep.push_back(int(k));
      if (static_cast<int>(keep.size()) < options.min_corners) break;
      PosePoints kept;
      kept.object.resize(3, keep.size());
      kept.image.resize(2, keep.size());
      for (std::size_t k = 0; k < keep.size(); ++k)
        kept.object.col(k) = found.object.col(keep[k]), kept.image.col(k) = found.image.col(keep[k]);
      out.refined = geometry::refine_pose(kept.object, kept.image, camera, rough.pose);
      out.corners = static_cast<int>(keep.size());
      out.points = std::move(kept);
    } catch (const InvalidInput&) {
      break;  // keep the last good pose
    }
  }
  return out;
}

}  // namespace semtwin::mapping
