// The precise step after the features: the marker's corners that both the reference render and
// the current pose show are aligned between the two images (align_patch), and the pose is refined
// on them: robustly, then on those within `inlier_px`. Repeated `passes` times, each pass from
// the pose the last one gave.
#pragma once

#include "geometry/camera.hpp"
#include "geometry/refine_pose.hpp"
#include "image/gray_image.hpp"
#include "mapping/marker_model.hpp"
#include "mapping/marker_pose.hpp"
#include "mapping/patch_alignment.hpp"
#include "mapping/reference_map.hpp"

namespace semtwin::mapping {

struct CornerRefinementOptions {  // no defaults here: MapperOptions holds them
  int passes;
  int min_corners;  // fewer aligned (or kept) corners: the pass gives up
  double inlier_px;
  PatchAlignmentOptions alignment;
};

struct CornerRefinement {
  geometry::RefinedPose refined;  // `start` when no pass succeeded
  int corners = 0;                // corners the pose rests on (0: none, the features' pose)
  PosePoints points;              // those corners: marker mm and their pixels in the frame, as measured
};

// A pass that fails (too few corners, a refinement that throws) ends the passes and keeps the last
// good pose. Nothing is done without passes or without the map's image.
CornerRefinement refine_on_corners(const ReferenceMap& map, const GrayImage& frame, const MarkerModel& marker,
                                   const geometry::Camera& camera, const geometry::RefinedPose& start,
                                   const CornerRefinementOptions& options);

}  // namespace semtwin::mapping
