// The template's side of the photometric step, the stages of sample_marker_surface: which render
// pixels show the marker, the brightness groups they fall in, each group's component blurred at
// every level, and the textured pixels kept.
//
// Promises: marker_pixels marks exactly the pixels (inside the marker's projected box and, with a
// mask, under it) whose ray meets the marker, with that point and its face kind; brightness_groups
// gives a group to each face kind with enough inner pixels and one more, last, for the rest;
// blurred_components splits the picture so that the groups' components add up to it at every
// level; add_textured_pixels keeps the inner pixels whose gradient passes the threshold, with
// every level's value and anisotropy part of every group.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "geometry/camera.hpp"
#include "geometry/pose.hpp"
#include "mapping/marker_model.hpp"
#include "mapping/photometric_alignment.hpp"

namespace semtwin::mapping::photometric {

// A group's share of a pixel below this (linear radiance) is left out of the model: the far tail
// of the smoothing, which would only cost time.
constexpr float kNegligible = 1e-5f;
// A face kind with fewer inner pixels than this has no group of its own.
constexpr int kMinGroupPixels = 50;

// Where the render shows the marker: inside its projected box (x0..x1, y0..y1), hit by a pixel's
// ray, and (with a mask) not hidden behind something else: support (255 there), the ray's point on
// the marker (xyz) and the face kind it meets (face: 0-11, -1 elsewhere).
struct MarkerPixels {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  cv::Mat support, xyz, face;
};

// Face kinds: 6 directions (2 * axis + (sign > 0)), on the plate (0-5) or on a cube (6-11).
// False where a box corner is behind the camera.
bool marker_pixels(int w, int h, const std::vector<std::uint8_t>& marker_mask, const MarkerModel& marker,
                   const geometry::Camera& camera, const geometry::Pose& camera_from_marker, MarkerPixels& out);

// Brightness groups: each face kind with at least kMinGroupPixels inner pixels (id[face], -1 for
// the others), and one for the rest of the picture (small faces, and what is behind the marker),
// the last. Returns their number.
int brightness_groups(const MarkerPixels& m, const cv::Mat& inner, std::array<int, 12>& id);

// The picture as a sum of one component per group (the pixels of that group, zero elsewhere),
// each smoothed at every blur level ([level][group]), level k at variance smoothing^2 + k step:
// the frame is then modelled as sum_g gain_g C_g + offset, so a face may change its shade (the
// illuminator sees it from another angle) without its edges being read as moving.
std::vector<std::vector<cv::Mat>> blurred_components(const cv::Mat& linear, const cv::Mat& face,
                                                     const std::array<int, 12>& id, int groups,
                                                     const MarkerSurfaceOptions& options);

// The textured pixels appended to `surface` (its groups and levels set): a pixel is kept where
// its gradient, on the whole picture at the middle level, is at least min_gradient_fraction of
// the 95th percentile's over the inner pixels.
void add_textured_pixels(const std::vector<std::vector<cv::Mat>>& level, const MarkerPixels& m, const cv::Mat& inner,
                         const MarkerSurfaceOptions& options, MarkerSurface& surface);

}  // namespace semtwin::mapping::photometric
