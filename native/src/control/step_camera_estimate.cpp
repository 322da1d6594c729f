#include "control/step_camera_estimate.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <string>
#include <utility>

#include "core/error.hpp"

namespace semtwin::control {

StepCameraEstimate::StepCameraEstimate(const Eigen::VectorXd& q, const Eigen::VectorXd& variance,
                                       std::vector<bool> wraps, double depth_bias_sigma_mm)
    : q_(q), wraps_(std::move(wraps)), bias_variance_(depth_bias_sigma_mm * depth_bias_sigma_mm) {
  if (!(depth_bias_sigma_mm > 0) || !std::isfinite(depth_bias_sigma_mm))
    throw InvalidInput("StepCameraEstimate: the depth bias' sigma must be positive");
  if (wraps_.size() != static_cast<std::size_t>(q.size()))
    throw InvalidInput("StepCameraEstimate: one wrap flag per joint");
  check_size(variance, "variance");
  const Eigen::Index n = q_.size();
  P_ = Eigen::MatrixXd::Zero(n + 1, n + 1);
  P_.topLeftCorner(n, n) = variance.asDiagonal();
  P_(n, n) = bias_variance_;
}

void StepCameraEstimate::check_size(const Eigen::VectorXd& v, const char* what) const {
  if (v.size() != q_.size())
    throw InvalidInput(std::string("StepCameraEstimate: ") + what + " has " + std::to_string(v.size()) +
                       " entries for " + std::to_string(q_.size()) + " joints");
  if (!v.allFinite()) throw InvalidInput(std::string("StepCameraEstimate: ") + what + " is not finite");
}

void StepCameraEstimate::check_measurement(const Eigen::VectorXd& z, const Eigen::VectorXd& noise_variance,
                                           const Eigen::VectorXd& g) const {
  check_size(z, "measurement");
  check_size(noise_variance, "noise variance");
  check_size(g, "depth direction");
  if (!(noise_variance.minCoeff() > 0)) throw InvalidInput("StepCameraEstimate: a noise variance is not positive");
}

Eigen::VectorXd StepCameraEstimate::sigma() const {
  return P_.diagonal().head(q_.size()).cwiseMax(0.0).cwiseSqrt();
}

double StepCameraEstimate::depth_bias_sigma_mm() const { return std::sqrt(std::max(P_(q_.size(), q_.size()), 0.0)); }

void StepCameraEstimate::carry(const Eigen::VectorXd& travel, const Eigen::VectorXd& variance) {
  check_size(travel, "travel");
  check_size(variance, "variance");
  q_ += travel;
  P_.diagonal().head(q_.size()) += variance;
}

void StepCameraEstimate::let_depth_bias_change() { P_(q_.size(), q_.size()) += bias_variance_; }

void StepCameraEstimate::fuse(const Eigen::VectorXd& z, const Eigen::VectorXd& noise_variance,
                              const Eigen::VectorXd& g) {
  check_measurement(z, noise_variance, g);
  const Eigen::Index n = q_.size();
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n + 1);
  H.leftCols(n).setIdentity();
  H.col(n) = g;
  Eigen::VectorXd innovation = z - q_ - g * b_;
  for (Eigen::Index k = 0; k < n; ++k)
    if (wraps_[static_cast<std::size_t>(k)]) innovation[k] = std::remainder(innovation[k], 360.0);
  const Eigen::MatrixXd R = noise_variance.asDiagonal();
  const Eigen::MatrixXd S = H * P_ * H.transpose() + R;
  const Eigen::MatrixXd gain = S.ldlt().solve(H * P_).transpose();  // P H^T S^-1
  const Eigen::VectorXd correction = gain * innovation;
  q_ += correction.head(n);
  b_ += correction[n];
  // Joseph form: P stays symmetric and positive through rounding.
  const Eigen::MatrixXd I_KH = Eigen::MatrixXd::Identity(n + 1, n + 1) - gain * H;
  P_ = I_KH * P_ * I_KH.transpose() + gain * R * gain.transpose();
}

void StepCameraEstimate::restart(const Eigen::VectorXd& z, const Eigen::VectorXd& sigma) {
  check_size(z, "measurement");
  check_size(sigma, "sigma");
  const Eigen::Index n = q_.size();
  q_ = z;
  b_ = 0;
  P_.setZero();
  P_.topLeftCorner(n, n) = sigma.cwiseProduct(sigma).asDiagonal();
  P_(n, n) = bias_variance_;
}

}  // namespace semtwin::control
