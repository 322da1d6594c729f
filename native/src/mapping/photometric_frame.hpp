// The frame's side of the photometric step: the window of the frame the marker can reach from the
// initial pose, that window as the model reads it (linearised, corrected by the response's
// exponent, smoothed), and the fixed per-pixel offsets the gain's map is taken at.
//
// Promises: frame_window holds every template pixel's projection at the initial pose and a
// window around them with room for max_shift_px and the smoothing, clamped to the frame, or says
// why there is none (behind the camera, out of the frame). ResponseFrame's image is the window
// linearised, raised to 1 + exponent and smoothed; its exponent is fitted only for a frame with
// something in it; steps of the exponent are kept within kMaxResponseStep and the bounds
// -+kMaxResponse.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "geometry/camera.hpp"
#include "geometry/pose.hpp"
#include "image/gray_image.hpp"
#include "mapping/photometric_alignment.hpp"

namespace semtwin::mapping::photometric {

// The frame's response correction is fitted as an exponent within 1 -+ this (down to a linear
// camera read through the set-up's gamma 0.45), in steps of at most kMaxResponseStep.
constexpr double kMaxResponse = 0.6;
constexpr double kMaxResponseStep = 0.05;
// The gain's map is in units of this many pixels.
constexpr double kSlopeScalePx = 100;

// The part of the frame the marker can reach from the initial pose, and where each template
// pixel projects there at that pose.
struct FrameWindow {
  std::vector<Eigen::Vector2d> start;  // each pixel's projection at the initial pose
  double ux0 = 1e18, uy0 = 1e18, ux1 = -1e18, uy1 = -1e18;  // their bounding box
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // the window, clamped to the frame
};

// Empty where the window is usable, else why not.
std::string frame_window(const MarkerSurface& surface, const GrayImage& frame, const geometry::Camera& camera,
                         const geometry::Pose& initial, const PhotometricOptions& options, FrameWindow& w);

// The frame as the model sees it: the window linearised, then (with the response's exponent in
// play) raised to 1 + response and smoothed, with that image's derivative in the exponent.
//
// The response's exponent: a wrong gamma leaves the faces' levels to their gains but bends every
// edge's profile, and bent profiles move the bright cubes' edges in or out together, a change of
// scale, i.e. of depth (gamma 0.5 where the set-up says 0.45: 0.06 mm along the line of sight).
struct ResponseFrame {
  cv::Mat linear;        // the window, linearised
  cv::Mat image, slope;  // smoothed at the current exponent; its derivative (only when fitted)
  double prior = 0;      // where the exponent starts and is pulled back to
  bool fitted = false;   // whether the exponent is fitted (else held at prior)
  double sigma_px = 0;   // the smoothing

  ResponseFrame(const GrayImage& frame, const FrameWindow& w, const MarkerSurface& surface,
                const PhotometricOptions& options);

  // The exponent after a step of it from `response`. The exponent changes the frame itself, and
  // Gauss-Newton's curvature leaves out how the frame's noise changes with it: on noisy frames
  // long steps swung between the bounds. Kept short; on far noisier frames than a camera's it may
  // still not settle, and the mapper then aligns them with the camera's exponent held.
  static double stepped(double response, double step);

  // Moves the frame to the exponent `next` from `current` (nothing when not fitted or unchanged).
  void update(double current, double next);
};

// The template's fixed per-pixel geometry in the frame: the offsets the gain's map is taken at,
// fixed at the initial projection (the gain's map is the frame's).
struct GainMap {
  std::vector<Eigen::Vector2d> across;  // from the marker's centre, in kSlopeScalePx
  std::vector<double> radial;           // squared distance from the principal point, likewise

  GainMap(const FrameWindow& w, const geometry::Camera& camera);
};

}  // namespace semtwin::mapping::photometric
