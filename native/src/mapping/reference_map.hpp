// The reference map (the paper's Fig. 11): SURF features of a virtual photograph of the marker,
// each with its exact 3D position on the marker, so that any later match to a captured frame is a
// 2D-3D correspondence. Built from a render whose camera_from_marker is known exactly.
#pragma once

#include <vector>

#include "features/surf.hpp"
#include "geometry/camera.hpp"
#include "geometry/pose.hpp"
#include "image/gray_image.hpp"
#include "mapping/marker_model.hpp"
#include "mapping/photometric_alignment.hpp"

namespace semtwin::mapping {

struct MapPoint {
  Eigen::Vector3d marker_xyz;  // mm, marker frame
  int plane = -1;              // MarkerModel plane id
};

struct ReferenceMap {
  SurfFeatures features;        // on the marker only
  std::vector<MapPoint> points;  // one per feature
  geometry::Pose camera_from_marker;  // of the render the map was built from
  GrayImage image;              // the render itself: the template for sub-pixel alignment
  MarkerSurface surface;        // its textured marker pixels with their 3D: photometric alignment
  int detected = 0;             // features found in the render before keeping those on the marker
};

// SURF's detection threshold (Bay's scale) for the mapping's references and frames: the one
// definition (bound as semtwin.HESSIAN_THRESHOLD).
constexpr double kHessianThreshold = 16.0;
// Where the marker is small in the IR view (the live engine, the controller's camera, the CLI's
// Cycles path): its weaker blobs are taken too (bound as semtwin.SMALL_MARKER_HESSIAN_THRESHOLD).
constexpr double kSmallMarkerHessianThreshold = 4.0;

// SURF as the mapping runs it on references and frames alike: Bay's 4 layers, with which the
// mapping was tuned and measured (docs/mapping.md), at kHessianThreshold; SURF's own default is 6
// layers at threshold 28 since the detector change of docs/surf.md.
inline SurfOptions mapping_surf_options() {
  SurfOptions o;
  o.layers = 4;
  o.hessian_threshold = kHessianThreshold;
  return o;
}

struct ReferenceMapOptions {
  SurfOptions surf = mapping_surf_options();
  // A feature is kept only if the marker shows the same face all around it, this far out: a blob
  // centred on an edge has no single 3D position.
  double face_margin_px = 1.0;
  MarkerSurfaceOptions surface;
};

// `marker_mask` (width x height, row-major, nonzero where the render shows the marker, e.g. its
// object-index pass) rules out features where something occludes the marker; empty: no
// occlusion. Throws InvalidInput for a mask of the wrong size.
ReferenceMap build_reference_map(const GrayImage& render, const std::vector<std::uint8_t>& marker_mask,
                                 const MarkerModel& marker, const geometry::Camera& camera,
                                 const geometry::Pose& camera_from_marker, const ReferenceMapOptions& options = {});

}  // namespace semtwin::mapping
