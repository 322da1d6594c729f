#include "mapping/photometric_step.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "mapping/photometric_projection.hpp"

namespace semtwin::mapping::photometric {

double weighted_scale(const SurfaceComponents& components, const PhotometricOptions& options, NoiseBands& bands,
                      MedianFinder& median, std::vector<double>& factor, std::vector<double>& magnitude,
                      PixelTerms& terms) {
  magnitude.clear();
  bands.factors(terms.brightness, terms.raw_residual, terms.used, options.noise_bands, factor);
  for (std::size_t i = 0; i < terms.used.size(); ++i) {
    if (!terms.used[i]) continue;
    const double s = factor[i];
    if (s != 1.0) {
      terms.rows[i].residual *= s;
      for (double& j : terms.rows[i].jacobian) j *= s;
      for (int e = components.first(i); e < components.first(i + 1); ++e) terms.component[e] *= s;
    }
    magnitude.push_back(std::abs(terms.rows[i].residual));
  }
  return std::max(1.4826 * median.of(magnitude), 1e-9);
}

void add_priors(const SurfaceModel& model, const ResponseFrame& frame, const PhotometricOptions& options,
                double sigma, Eigen::MatrixXd& normal, Eigen::VectorXd& gradient) {
  const int groups = static_cast<int>(model.gain.size());
  const double mean_gain = model.gain.mean();
  for (int g = 0; g < groups; ++g) {
    const double damping = 1e-6 * normal.diagonal().head<6>().maxCoeff() + 1e-12;
    normal(kDense + g, kDense + g) += damping;
    gradient(kDense + g) += damping * (model.gain[g] - mean_gain);
  }
  if (frame.fitted) {
    const double weight = sigma * sigma / (options.response_prior_sigma * options.response_prior_sigma);
    normal(kResponse, kResponse) += weight;
    gradient(kResponse) += weight * (model.response - frame.prior);
  }
  for (int index : {kSlopeX, kSlopeY, kFalloff}) {
    const double damping = 1e-6 * normal.diagonal().head<6>().maxCoeff() + 1e-12;
    normal(index, index) += damping;
    gradient(index) += damping * (index == kSlopeX ? model.slope_x : index == kSlopeY ? model.slope_y : model.falloff);
  }
}

double fit_rms(const PixelTerms& terms, double huber) {
  double squares = 0;
  for (std::size_t i = 0; i < terms.used.size(); ++i) {
    if (!terms.used[i]) continue;
    const double a = std::abs(terms.rows[i].residual);
    squares += (a <= huber ? 1.0 : huber / a) * terms.raw_residual[i] * terms.raw_residual[i];
  }
  return std::sqrt(squares / terms.count);
}

Eigen::VectorXd solve_step(const SurfaceModel& model, const ModelBounds& bounds, bool anisotropic,
                           bool gain_gradient, bool fit_response, Eigen::MatrixXd& normal, Eigen::VectorXd& gradient) {
  // A parameter held where it is (at a bound, or switched off): solve for the rest.
  auto hold = [&](int index) {
    normal.row(index).setZero();
    normal.col(index).setZero();
    normal(index, index) = 1;
    gradient(index) = 0;
  };
  if (!anisotropic) hold(kAnisotropy);
  if (!gain_gradient) hold(kSlopeX), hold(kSlopeY), hold(kFalloff);
  if (!fit_response) hold(kResponse);
  Eigen::VectorXd step = normal.ldlt().solve(-gradient);
  const double variance = model.variance, anisotropy = model.anisotropy, response = model.response;
  const bool blur_bound =
      (variance <= 0 && step(kBlur) < 0) || (variance >= bounds.max_variance && step(kBlur) > 0);
  const bool anisotropy_bound = (anisotropy <= -bounds.max_anisotropy && step(kAnisotropy) < 0) ||
                                (anisotropy >= bounds.max_anisotropy && step(kAnisotropy) > 0);
  const bool response_bound = (response <= -kMaxResponse && step(kResponse) < 0) ||
                              (response >= kMaxResponse && step(kResponse) > 0);
  if (blur_bound || anisotropy_bound || response_bound) {
    if (blur_bound) hold(kBlur);
    if (anisotropy_bound) hold(kAnisotropy);
    if (response_bound) hold(kResponse);
    step = normal.ldlt().solve(-gradient);
  }
  return step;
}

bool apply_step(const Eigen::VectorXd& step, const MarkerSurface& surface, const geometry::Camera& camera,
                const ModelBounds& bounds, const PhotometricOptions& options, ResponseFrame& frame,
                SurfaceModel& model) {
  const int groups = static_cast<int>(model.gain.size());
  const geometry::Pose& pose = model.pose;
  const Eigen::Matrix3d dR = geometry::rotation_from_vector(step.head<3>());
  const geometry::Pose next{dR * pose.R, pose.t + step.segment<3>(3)};
  double moved = 0;
  for (std::size_t i = 0; i < surface.size(); i += 8) {
    const Eigen::Vector3d a = pose * surface.marker_xyz[i], b = next * surface.marker_xyz[i];
    if (a.z() > 0 && b.z() > 0) moved = std::max(moved, (project(camera, a) - project(camera, b)).norm());
  }
  const double next_variance = std::clamp(model.variance + step(kBlur), 0.0, bounds.max_variance);
  const double next_anisotropy =
      std::clamp(model.anisotropy + step(kAnisotropy), -bounds.max_anisotropy, bounds.max_anisotropy);
  model.pose = next;
  model.offset += step(kOffset);
  model.slope_x += step(kSlopeX);
  model.slope_y += step(kSlopeY);
  model.falloff += step(kFalloff);
  const double next_response = ResponseFrame::stepped(model.response, step(kResponse));
  model.gain += step.tail(groups);
  const bool converged = moved < options.tolerance_px && std::abs(next_variance - model.variance) < 1e-3 &&
                         std::abs(next_anisotropy - model.anisotropy) < 1e-3 &&
                         std::abs(next_response - model.response) < kResponseTolerance;
  frame.update(model.response, next_response);
  model.response = next_response;
  model.variance = next_variance;
  model.anisotropy = next_anisotropy;
  return converged;
}

}  // namespace semtwin::mapping::photometric
