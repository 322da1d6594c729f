// The photometric step's model of the frame and its linearisation: the parameters fitted, the
// brightness they start from, and per pixel the residual (frame - model) and its derivatives.
//
// Promises: initial_brightness gives every group the one least-squares gain (and the offset) from
// template to frame at the initial pose; linearise_pixels gives, for every template pixel in view
// whose sampling support is in the window, the residual and its derivatives in the dense
// parameters (the pose's as the perturbation R <- exp(w) R, t <- t + v, with the frame's
// interpolated gradient) and the gains' entries (minus their components), and counts them. The
// derivatives are exact but for two terms left out: the lens distortion's part of the
// projection's Jacobian, and, in the blur's column, how the anisotropy's part changes with the
// blur. Neither moves where the iteration settles (the residuals have them), only how fast.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "geometry/camera.hpp"
#include "geometry/pose.hpp"
#include "mapping/photometric_alignment.hpp"
#include "mapping/photometric_frame.hpp"
#include "mapping/photometric_normal_equations.hpp"
#include "mapping/surface_components.hpp"

namespace semtwin::mapping::photometric {

// The parameters' places in the step (after rotation 3 and translation 3), then one gain per
// brightness group from kDense on.
constexpr int kBlur = 6, kAnisotropy = 7, kOffset = 8, kSlopeX = 9, kSlopeY = 10, kFalloff = 11, kResponse = 12;
constexpr int kDense = kPhotometricDense;

// What the alignment fits. The model of a pixel at frame offset (xi, eta) from the marker's centre
// and rho from the principal point (in units of kSlopeScalePx):
//   offset + (1 + slope_x xi + slope_y eta + falloff rho^2) S,  S = sum_g gain_g C_g,
// C_g the group's component at the blur (variance, anisotropy). The fall-off is vignetting's
// leading term: about the image's centre, a marker there sees no slope, only a curvature, which
// reads as a change of scale just the same. `response` is the exponent beyond the set-up's (the
// frame's values to the power 1 + response).
struct SurfaceModel {
  geometry::Pose pose;
  double variance = 0, anisotropy = 0;
  Eigen::VectorXd gain;
  double offset = 0, slope_x = 0, slope_y = 0, falloff = 0;
  double response = 0;

  // The gain's factor at a pixel `across` the frame from the marker's centre, `radial` from the
  // principal point.
  double spread(const Eigen::Vector2d& across, double radial) const {
    return 1 + slope_x * across.x() + slope_y * across.y() + falloff * radial;
  }
};

// The bounds the blur and its anisotropy stay within (the exponent's are kMaxResponse).
struct ModelBounds {
  double max_variance = 0, max_anisotropy = 0;
};

// The blur within the template's levels; the anisotropy within -+max_anisotropy_px2, or none.
ModelBounds model_bounds(const MarkerSurface& surface, const PhotometricOptions& options, bool anisotropic);

// The model at the start: the initial pose, blur and anisotropy (within the bounds), the frame's
// starting exponent, and one gain per group, not yet set (initial_brightness sets them).
SurfaceModel starting_model(const geometry::Pose& initial, const ModelBounds& bounds, const ResponseFrame& frame,
                            const PhotometricOptions& options, int groups);

// Brightness: one least-squares gain and offset from render to frame at the initial pose, for
// every group to start from. Empty where it could be fitted, else why not.
std::string initial_brightness(SurfaceComponents& components, const cv::Mat& image, const FrameWindow& w,
                               std::size_t n, const PhotometricOptions& options, SurfaceModel& model);

// Per pixel, the model's residual and Jacobian at the current parameters, and what the weighted
// sums need once the robust scale is known (the gains' Jacobian is -component, per entry).
struct PixelTerms {
  std::vector<PixelLinearisation> rows;
  std::vector<double> component;  // per (pixel, active group) entry
  std::vector<char> used;         // the pixel is in view and its support in the frame
  std::vector<double> brightness, raw_residual;  // per pixel: model, frame - model (unweighted)
  std::vector<Eigen::Vector3d> points;  // in the camera, at the iteration's pose
  std::vector<Eigen::Vector2d> pixels;  // where they project, in the frame
  int count = 0;                        // pixels used

  PixelTerms(std::size_t n, std::size_t entries)
      : rows(n, PixelLinearisation{}), component(entries), used(n), brightness(n), raw_residual(n), points(n),
        pixels(n) {}
};

// The model's residuals and their derivatives at every pixel in view (terms.count of them).
void linearise_pixels(const MarkerSurface& surface, SurfaceComponents& components, const geometry::Camera& camera,
                      const ResponseFrame& frame, const FrameWindow& w, const GainMap& map,
                      const SurfaceModel& model, PixelTerms& terms);

}  // namespace semtwin::mapping::photometric
