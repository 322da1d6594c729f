// A frame's 2D-3D correspondences to the marker and the paper's filters that drop the wrong ones:
// static background, outside the marker's predicted outline, off the homography of the marker
// plane they claim to lie on. A dropped correspondence stays in the list with the stage that
// dropped it, for the debugging images.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "features/matcher.hpp"
#include "features/surf.hpp"
#include "geometry/camera.hpp"
#include "mapping/marker_model.hpp"
#include "mapping/reference_map.hpp"

namespace semtwin::mapping {

// The stage that dropped a correspondence (FrameResult::dropped_at holds these as ints).
enum class Dropped { kept = 0, static_point = 1, outside_marker = 2, off_plane = 3, reprojection = 4 };
const char* to_string(Dropped dropped);  // as the debugging images label it: "inlier", "static", ...

// Where a correspondence's 3D position comes from (FrameResult::source holds these as ints).
enum class CorrespondenceSource { map = 0, previous_frame = 1 };

struct Correspondence {
  int feature;                  // index into the frame's features
  Eigen::Vector3d marker_xyz;   // mm, marker frame
  int plane;                    // MarkerModel plane id
  CorrespondenceSource source;
  Dropped dropped = Dropped::kept;
};

// The last good frame's inlier features with their marker coordinates: the t -> t+1 matches.
struct TrackedFeatures {
  SurfFeatures features;
  std::vector<MapPoint> points;  // one per feature
};

struct Correspondences {
  std::vector<Correspondence> list;
  // Per frame feature: how far it moved from its previous-frame match (px), NaN where it has none.
  std::vector<double> moved_px;
};

// Real-to-virtual matches (frame -> map) first; then t -> t+1 matches (frame -> previous) for
// features the map did not pair, unless the map already gave that 3D point to another feature
// (one of the two would be wrong, and the pose would see one physical point twice).
Correspondences merge_matches(const SurfFeatures& frame, const ReferenceMap& map, const std::vector<Match>& to_map,
                              const TrackedFeatures& previous, const std::vector<Match>& to_previous);

// Filter 1: when the marker's points moved more than `moving_px` (median), those that moved less
// than `static_px` belong to the chamber's background.
void drop_static_points(Correspondences& c, double static_px, double moving_px);

// Filter 2: farther than `margin_px` outside the predicted outline (pixels, convex; empty: no-op).
void drop_outside_outline(std::vector<Correspondence>& list, const std::vector<Feature>& features,
                          const std::vector<Eigen::Vector2d>& outline, double margin_px);

// Filter 3: each marker plane maps to the image by a homography; its points off it are dropped,
// and so are all points of a plane whose homography is not found. Planes with fewer than
// `min_plane_points` are left for the final reprojection. Returns the indices (into `list`) of
// the survivors of the plane with the most of them (empty when no plane was checked).
std::vector<int> drop_off_plane(std::vector<Correspondence>& list, const std::vector<Feature>& features,
                                const MarkerModel& marker, const geometry::Camera& camera, double threshold_px,
                                int min_plane_points);

// The indices of the correspondences not dropped.
std::vector<int> kept(const std::vector<Correspondence>& list);

}  // namespace semtwin::mapping
