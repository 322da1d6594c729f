// Where the last good pose puts things in the next frame: the marker's outline, the region SURF
// searches, and each known point's pixel (for guided matching).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "features/feature.hpp"
#include "features/surf.hpp"
#include "geometry/camera.hpp"
#include "geometry/pose.hpp"
#include "mapping/marker_model.hpp"
#include "mapping/reference_map.hpp"

namespace semtwin::mapping {

// The convex hull, in pixels, of the marker's corners seen from `camera_from_marker`; empty when a
// corner is behind the camera (no usable prediction).
std::vector<Eigen::Vector2d> predicted_outline(const MarkerModel& marker, const geometry::Camera& camera,
                                               const geometry::Pose& camera_from_marker);

// The outline's bounding box grown by `margin_px` and clipped to the frame; empty (search the whole
// frame) when the outline is empty or the clipped box is under 32 px either way.
Region search_region(const std::vector<Eigen::Vector2d>& outline, double margin_px, int width, int height);

// Each point's pixel from `camera_from_marker` (2 x points); NaN for a point behind the camera,
// which guided matching then never pairs.
Eigen::Matrix2Xd predicted_pixels(const std::vector<MapPoint>& points, const geometry::Camera& camera,
                                  const geometry::Pose& camera_from_marker);

// Whether `f` lies within `radius_px` of any of the predicted pixels (match_guided's own test, so
// that a feature near none of them need not be described).
bool near_any(const Eigen::Matrix2Xd& predicted_px, const Feature& f, double radius_px);

}  // namespace semtwin::mapping
