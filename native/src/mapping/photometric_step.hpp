// The photometric step's Gauss-Newton iteration, less the sums themselves
// (photometric_normal_equations.hpp): the pixels' weights and robust scale, the weak priors, the
// residual's RMS, the step solved with parameters held at their bounds, and the step applied.
//
// Promises: weighted_scale scales each used pixel's row by its noise band's factor and returns
// 1.4826 times the median absolute weighted residual (at least 1e-9); add_priors changes only the
// diagonal and the gradient of the gains, the gain's slopes and fall-off and (when fitted) the
// exponent; solve_step solves normal * step = -gradient with switched-off parameters held (a zero
// step) and, where the step would push the blur, the anisotropy or the exponent beyond a bound,
// held there as well; apply_step moves the model by the step, keeps every parameter within its
// bounds, and reports convergence.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "geometry/camera.hpp"
#include "mapping/median_finder.hpp"
#include "mapping/noise_bands.hpp"
#include "mapping/photometric_alignment.hpp"
#include "mapping/photometric_frame.hpp"
#include "mapping/photometric_model.hpp"
#include "mapping/surface_components.hpp"

namespace semtwin::mapping::photometric {

// Convergence in the exponent: a fifth of one frame's scatter in it.
constexpr double kResponseTolerance = 3e-3;

// Each used pixel weighted by the residual's spread at its brightness (the noise bands), then the
// robust scale: 1.4826 times the median absolute weighted residual. `factor` and `magnitude` are
// work space, kept between iterations.
double weighted_scale(const SurfaceComponents& components, const PhotometricOptions& options, NoiseBands& bands,
                      MedianFinder& median, std::vector<double>& factor, std::vector<double>& magnitude,
                      PixelTerms& terms);

// The weak priors that keep parameters the pixels barely see where they are: a group barely in
// view (the rest: what is behind the marker) keeps its gain near the others'; the gain's slopes
// and fall-off are pulled to zero, so that a marker too small or too flat to show them leaves them
// there; the response's exponent is pulled to its start (in the residuals' own units: sigma).
void add_priors(const SurfaceModel& model, const ResponseFrame& frame, const PhotometricOptions& options,
                double sigma, Eigen::MatrixXd& normal, Eigen::VectorXd& gradient);

// The Huber-weighted RMS residual in the frame's units, unweighted by the noise bands: passes
// against different renders compare by it (render_loop's fits_better).
double fit_rms(const PixelTerms& terms, double huber);

// The Gauss-Newton step from the normal equations, with the parameters switched off held, and
// again with those held that the step would push beyond their bounds. `normal` is left as solved
// (the pose's covariance is read from it).
Eigen::VectorXd solve_step(const SurfaceModel& model, const ModelBounds& bounds, bool anisotropic,
                           bool gain_gradient, bool fit_response, Eigen::MatrixXd& normal, Eigen::VectorXd& gradient);

// Applies a step to the model (the blur and anisotropy clamped to their bounds, the exponent
// kept short, the frame moved to the new exponent); true where it has converged: no marker pixel
// (of every eighth) moved by tolerance_px, and the blur and exponent barely changed.
bool apply_step(const Eigen::VectorXd& step, const MarkerSurface& surface, const geometry::Camera& camera,
                const ModelBounds& bounds, const PhotometricOptions& options, ResponseFrame& frame,
                SurfaceModel& model);

}  // namespace semtwin::mapping::photometric
