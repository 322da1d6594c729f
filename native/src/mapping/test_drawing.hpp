// For tests: a quick painter's-algorithm picture of the marker's boxes over a textured background,
// a stand-in for a Cycles render that C++ tests can make in microseconds. Faces are shaded by
// their direction, so each plane has its own grey, as under the IR illuminator.
#pragma once

#include <map>
#include <string>

#include <opencv2/core.hpp>

#include "geometry/camera.hpp"
#include "geometry/pose.hpp"
#include "image/gray_image.hpp"
#include "kinematics/kinematic_tree.hpp"
#include "mapping/marker_model.hpp"
#include "mapping/reference_map.hpp"
#include "mapping/render_loop.hpp"
#include "setup/setup.hpp"

namespace semtwin::mapping::testing {

struct Drawing {
  cv::Mat image;  // CV_32F, 0..255
  cv::Mat mask;   // CV_8U, 255 where the marker is
};

// Faces are filled on a grid `supersampling` times finer and averaged down, so an edge moves in
// steps of about 1 / supersampling px (less where it is slanted): tests of sub-pixel accuracy
// need a fine grid.
Drawing draw_marker(const MarkerModel& marker, const geometry::Camera& camera, const geometry::Pose& camera_from_marker,
                    int width, int height, double noise_sigma = 0.0, unsigned seed = 1, int supersampling = 4);

GrayImage to_gray(const cv::Mat& image);

// The reference set-up as the mapping tests and benchmark draw it: one encoding (sRGB) for the
// reference and the frames, the camera without distortion, and what they need of the kinematics.
struct DrawnRig {
  Setup setup;
  KinematicTree tree;
  MarkerModel marker;
  geometry::Camera camera;

  DrawnRig();
  geometry::Pose camera_from_marker(const Configuration& q) const;
  Drawing picture(const Configuration& q, double noise, unsigned seed = 1, int supersampling = 8) const;
  GrayImage frame(const Configuration& q, double noise, unsigned seed = 1, int supersampling = 8) const;
  // The map of a drawing at `q` (noise-free unless told), the marker's mask as its occlusion mask.
  ReferenceMap map_at(const Configuration& q, double noise = 0.0, unsigned seed = 1, int supersampling = 8) const;
  // A drawing as the render loop's Renderer returns it, and the map of such a view taken at `q`.
  VirtualView view(const Configuration& q, double noise, unsigned seed = 1) const;
  ReferenceMap map_of(const VirtualView& view, const Configuration& q) const;
  // Home with the named joints moved, quantised to the stage's steps.
  Configuration at(const std::map<std::string, double>& values) const;
};

}  // namespace semtwin::mapping::testing
