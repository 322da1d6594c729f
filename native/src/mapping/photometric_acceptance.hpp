// The photometric step's verdict on a converged fit and the pose's confidence.
//
// Promises: acceptance refuses (with the reason) a fit that moved any template pixel more than
// max_shift_px from its initial projection, or whose model correlates with the frame less than
// min_correlation over the pixels used (a flat, black or unrelated picture fits with a zero
// gain), and sets shift_px to that largest motion. pose_covariance is the pose's block of the
// inverse normal matrix times the residual variance (the sum of squared weighted residuals over
// pixels - parameters) times the smoothing's noise-equivalent area, rotation in degrees.
#pragma once

#include <string>

#include <Eigen/Core>

#include "geometry/camera.hpp"
#include "mapping/photometric_alignment.hpp"
#include "mapping/photometric_frame.hpp"
#include "mapping/photometric_model.hpp"
#include "mapping/surface_components.hpp"

namespace semtwin::mapping::photometric {

// Empty where accepted, else why not. `shift_px` is raised to the largest motion (start it at 0).
std::string acceptance(const MarkerSurface& surface, SurfaceComponents& components, const geometry::Camera& camera,
                       const FrameWindow& w, const GainMap& map, const SurfaceModel& model, const PixelTerms& terms,
                       const PhotometricOptions& options, double& shift_px);

// Marginal covariance of the pose (brightness and blur integrated out), degrees and mm: the
// residuals of neighbouring pixels are correlated by the smoothing, so the fit's sigma^2 is scaled
// by the smoothing kernel's noise-equivalent area (4 pi sigma^2).
Eigen::Matrix<double, 6, 6> pose_covariance(const Eigen::MatrixXd& normal, const PixelTerms& terms,
                                            double smoothing_sigma_px);

}  // namespace semtwin::mapping::photometric
