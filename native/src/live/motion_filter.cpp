#include "live/motion_filter.hpp"

#include <Eigen/Cholesky>
#include <cmath>

#include "core/error.hpp"

namespace semtwin::live {

MotionFilter::MotionFilter(const MotionFilterOptions& options)
    : options_(options), n_(static_cast<int>(options.acceleration_density.size())) {
  if (n_ == 0 || !options.acceleration_density.allFinite() || (options.acceleration_density.array() < 0).any())
    throw InvalidInput("MotionFilter: one finite, non-negative acceleration density per joint is needed");
  if (!(options.restart_sigma > 0) || !(options.initial_velocity_sigma >= 0))
    throw InvalidInput("MotionFilter: restart_sigma must be positive and initial_velocity_sigma non-negative");
  x_ = Eigen::VectorXd::Zero(2 * n_);
  P_ = Eigen::MatrixXd::Identity(2 * n_, 2 * n_);
}

void MotionFilter::start(double time_s, const Eigen::VectorXd& z, const Eigen::MatrixXd& R) {
  started_ = true;
  t_ = time_s;
  x_.setZero();
  x_.head(n_) = z;
  P_.setZero();
  P_.topLeftCorner(n_, n_) = R;
  P_.bottomRightCorner(n_, n_).diagonal().setConstant(options_.initial_velocity_sigma * options_.initial_velocity_sigma);
}

Eigen::VectorXd MotionFilter::predict(double time_s) const {
  const double dt = std::max(0.0, time_s - t_);
  return x_.head(n_) + dt * x_.tail(n_);
}

void MotionFilter::update(double time_s, const Eigen::VectorXd& z, const Eigen::MatrixXd& R) {
  if (z.size() != n_ || R.rows() != n_ || R.cols() != n_)
    throw InvalidInput("MotionFilter: a measurement of " + std::to_string(z.size()) + " joints for a filter of " +
                       std::to_string(n_));
  if (!z.allFinite() || !R.allFinite() || !std::isfinite(time_s))
    throw InvalidInput("MotionFilter: the measurement, its covariance and its time must be finite");
  if (!started_ || time_s < t_) {
    start(time_s, z, R);
    return;
  }
  // Predict: x <- F x, P <- F P F^T + Q (white acceleration over dt, per joint).
  const double dt = time_s - t_;
  Eigen::MatrixXd F = Eigen::MatrixXd::Identity(2 * n_, 2 * n_);
  F.topRightCorner(n_, n_).diagonal().setConstant(dt);
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(2 * n_, 2 * n_);
  for (int i = 0; i < n_; ++i) {
    const double q = options_.acceleration_density[i];
    Q(i, i) = q * dt * dt * dt / 3;
    Q(i, n_ + i) = Q(n_ + i, i) = q * dt * dt / 2;
    Q(n_ + i, n_ + i) = q * dt;
  }
  const Eigen::VectorXd x = F * x_;
  const Eigen::MatrixXd P = F * P_ * F.transpose() + Q;
  // Update with the position measurement.
  const Eigen::VectorXd innovation = z - x.head(n_);
  const Eigen::MatrixXd S = P.topLeftCorner(n_, n_) + R;
  const Eigen::LDLT<Eigen::MatrixXd> S_ldlt(S);
  if (S_ldlt.info() != Eigen::Success || !S_ldlt.isPositive()) {
    start(time_s, z, R);
    ++restarts_;
    return;
  }
  const double mahalanobis2 = innovation.dot(S_ldlt.solve(innovation));
  if (mahalanobis2 > options_.restart_sigma * options_.restart_sigma) {
    start(time_s, z, R);
    ++restarts_;
    return;
  }
  const Eigen::MatrixXd K = S_ldlt.solve(P.leftCols(n_).transpose()).transpose();  // P H^T S^-1
  x_ = x + K * innovation;
  // Joseph form keeps P symmetric and positive through rounding.
  Eigen::MatrixXd I_KH = Eigen::MatrixXd::Identity(2 * n_, 2 * n_);
  I_KH.leftCols(n_) -= K;
  P_ = I_KH * P * I_KH.transpose() + K * R * K.transpose();
  t_ = time_s;
}

}  // namespace semtwin::live
