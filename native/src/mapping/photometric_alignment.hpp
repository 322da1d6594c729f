// Direct (photometric) alignment of the marker: every textured pixel of the twin's render, with
// its exact 3D point on the marker, is projected into the frame at a trial pose and compared with
// the frame's intensity there; Gauss-Newton over the pose (6) and an affine change of brightness
// (gain, offset) and the camera's extra blur minimises the robust sum of squared differences.
//
// Why: features and corner patches use a few dozen points, each biased by how the camera's blur
// and tone curve reshape the marker's edges. Blur moves the level lines of the small convex cubes
// (with their curvature), so a sharper template reads a blurrier frame as a change of scale: 0.7 px
// of blur put the marker 0.23 mm off along the line of sight at 100 mm. So the
// comparison is on linear radiance (where gain and black level are affine) and the template is
// blurred as the frame is, the blur being estimated with the pose. An analogue camera blurs more
// along its lines than across them (line jitter, the video bandwidth); an isotropic blur model
// reads that difference as scale too (0.15 px of line jitter: 36 um), so the blur has an
// anisotropic part as well, to first order (the heat equation: d/d(var_x) = 1/2 d2/dx2). Both
// images are also smoothed alike against noise. Used after the corner step, from its pose: the
// basin is about 1-2 px.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "geometry/camera.hpp"
#include "geometry/pose.hpp"
#include "image/gray_image.hpp"
#include "image/tone_response.hpp"
#include "mapping/marker_model.hpp"
#include "mapping/noise_bands.hpp"

namespace semtwin::mapping {

// The marker's appearance in one render: the template of the alignment. Each textured pixel has
// its 3D point and, per brightness group (a face kind of the plate or the cubes, and the rest),
// that group's share of the linear radiance there after the smoothing and `levels` further
// blurs of variance k * blur_step_px2 (k = 0 .. levels - 1), between which the alignment
// interpolates.
struct MarkerSurface {
  std::vector<Eigen::Vector3d> marker_xyz;  // mm, where each pixel's ray meets the marker
  std::vector<float> values;                // values[(i * levels + k) * groups + g]
  std::vector<float> anisotropy;            // same layout: 1/2 (d2/dx2 - d2/dy2) of each value
  std::vector<std::uint32_t> active;        // per pixel: bit g set where group g contributes
  int levels = 0;
  int groups = 0;
  double blur_step_px2 = 0;
  double smoothing_sigma_px = 0;            // the frame is smoothed alike before comparison
  std::size_t size() const { return marker_xyz.size(); }
  bool empty() const { return marker_xyz.empty(); }
};

struct MarkerSurfaceOptions {
  ToneResponse render_response = ToneResponse::srgb();  // what the twin's PNG renders hold
  double smoothing_sigma_px = 1.0;
  // Keep pixels whose smoothed gradient is at least this fraction of the 95th percentile over
  // the marker (flat pixels add only noise), at least 2 sigma of the widest blur level inside the
  // marker's silhouette
  // (nearer, the smoothing mixes in what is behind the marker, which does not move with it).
  double min_gradient_fraction = 0.15;
  int blur_levels = 13;          // extra blur of the frame over the render: up to sqrt(12 * step)
  double blur_step_px2 = 0.25;
};

// Throws InvalidInput for a mask of the wrong size or a non-positive smoothing.
MarkerSurface sample_marker_surface(const GrayImage& render, const std::vector<std::uint8_t>& marker_mask,
                                    const MarkerModel& marker, const geometry::Camera& camera,
                                    const geometry::Pose& camera_from_marker, const MarkerSurfaceOptions& options = {});

struct PhotometricOptions {
  ToneResponse frame_response = ToneResponse::power(0.45);  // the camera's, from its calibration
  int max_iterations = 30;
  double tolerance_px = 1e-3;  // stop when the update moves no pixel by more than this
  double huber_k = 1.345;      // in robust standard deviations of the residual
  int min_pixels = 200;        // fewer textured pixels in view: no alignment
  double max_shift_px = 3.0;   // further from the initial pose than this: a wrong basin, refused
  double min_correlation = 0.8;  // between the fitted model and the frame, over the marker's pixels
  double initial_blur_px = 0.7;  // where the blur estimate starts
  // Estimate the blur's anisotropy (variance along the lines minus across, halved) with the rest;
  // bounded by +-max_anisotropy_px2, where the first-order model still holds.
  bool anisotropic_blur = true;
  double max_anisotropy_px2 = 0.5;
  double initial_anisotropy_px2 = 0;  // where the anisotropy estimate starts
  // The frame's brightness beyond one gain per face: a gain that changes linearly across the
  // frame (an illuminator's fall-off) and falls off with the square of the distance from the
  // principal point (vignetting). Left out, either reads as a change of scale, i.e. of depth:
  // the IR camera model's 25 % at the corners moved the reference marker 6 um.
  bool gain_gradient = true;
  // The camera's response beyond frame_response: the linearised frame raised to a power fitted
  // with the rest (a camera of gamma 0.5 read through the set-up's 0.45 needs 0.9). Left out, a
  // wrong gamma reads as depth (0.06 mm at 0.5 and 0.15 mm at 0.38 along the line of sight). On by
  // default: over 20 drawn cameras on Cycles scenes the home depth bias's spread halves (sd 150 ->
  // 70 um) and stops following the gamma, for a noisier frame (scatter 66 -> 84 um; docs/results.md);
  // the Cycles-reference path of `semtwin map` turns it off (blender/map_run.py).
  bool response_exponent = true;
  // Where the exponent starts, and is held when not fitted: the camera's, as far as it is known.
  double initial_response_exponent = 1;
  // A prior on the exponent about its start (1 sigma): a frame whose render was taken far from its
  // pose must not bend the curve to make up for faces that look different.
  double response_prior_sigma = 0.1;
  // Each pixel weighted by the residual's spread at its brightness (mapping/noise_bands.hpp) rather
  // than one noise level for all; bands = 1 for the unweighted fit.
  NoiseBandsOptions noise_bands;
};

struct PhotometricAlignment {
  bool ok = false;
  std::string message;  // why not, when !ok
  geometry::Pose pose;  // camera_from_marker
  // Of (rotation vector about the camera axes in degrees, t in mm), as refine_pose gives it; the
  // residuals of neighbouring pixels are correlated by the smoothing, so the fit's sigma^2 is
  // scaled by the smoothing kernel's noise-equivalent area (4 pi sigma^2).
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  double rms = 0;       // residual RMS, linear radiance (0..1)
  double gain = 1, offset = 0;  // the brightest group's gain; the offset
  Eigen::Vector2d gain_slope = Eigen::Vector2d::Zero();  // relative gain change per 100 px in x, y
  double response_exponent = 1;  // the power the linearised frame was raised to (1: the set-up's curve)
  double gain_falloff = 0;  // relative gain change per (100 px)^2 of squared distance from the principal point
  double blur_px = 0;   // the frame's blur over the render's (Gaussian sigma)
  double anisotropy_px2 = 0;  // (var_x - var_y) / 2 of that blur, px^2
  int pixels = 0, iterations = 0;
  double shift_px = 0;  // largest image motion of a marker pixel from the initial pose
};

// Never throws for a bad frame: returns !ok with the reason (marker out of view, too few pixels,
// no convergence, a shift beyond max_shift_px).
PhotometricAlignment align_marker_surface(const MarkerSurface& surface, const GrayImage& frame,
                                          const geometry::Camera& camera, const geometry::Pose& initial,
                                          const PhotometricOptions& options = {});

}  // namespace semtwin::mapping
