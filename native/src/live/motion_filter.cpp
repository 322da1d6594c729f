#include "live/motion_filter.hpp"

#include <Eigen/Cholesky>
#include <cmath>

#include "core/error.hpp"

namespace semtwin::live {

MotionFilter::MotionFilter(const MotionFilterOptions& options)
    : options_(options), n_(static_cast<int>(options.acceleration_density.size())) {
  if (n_ == 0 || !options.acceleration_density.allFinite() || (options.acceleration_density.array() < 0).any())
    throw InvalidInput("MotionFilter: one finite, non-negative acceleration density per joint is needed");
  if (!(options.restart_sigma > 0) || !(options.initial_velocity_sigma >= 0) || options.restart_after < 1)
    throw InvalidInput("MotionFilter: restart_sigma must be positive, initial_velocity_sigma non-negative and "
                       "restart_after at least 1");
  if (!(options.rest_density_fraction >= 0 && options.rest_density_fraction < 1) || !(options.switch_rate_hz > 0))
    throw InvalidInput("MotionFilter: rest_density_fraction must be in [0, 1) and switch_rate_hz positive");
  models_.push_back({false, options.acceleration_density, Eigen::VectorXd::Zero(2 * n_), Eigen::MatrixXd::Identity(2 * n_, 2 * n_)});
  if (options.rest_density_fraction > 0)
    models_.push_back({true, options.acceleration_density * options.rest_density_fraction, models_[0].x, models_[0].P});
  mu_ = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(models_.size()), 1.0 / static_cast<double>(models_.size()));
  x_ = models_[0].x;
  P_ = models_[0].P;
}

void MotionFilter::start(double time_s, const Eigen::VectorXd& z, const Eigen::MatrixXd& R) {
  started_ = true;
  set_aside_in_a_row_ = 0;
  t_ = time_s;
  for (Model& m : models_) {
    m.x.setZero();
    m.x.head(n_) = z;
    m.P.setZero();
    m.P.topLeftCorner(n_, n_) = R;
    if (!m.at_rest)
      m.P.bottomRightCorner(n_, n_).diagonal().setConstant(options_.initial_velocity_sigma * options_.initial_velocity_sigma);
  }
  mu_.setConstant(1.0 / static_cast<double>(models_.size()));
  combine();
}

void MotionFilter::check(double time_s, const Eigen::VectorXd& z, const Eigen::MatrixXd& R) const {
  if (z.size() != n_ || R.rows() != n_ || R.cols() != n_)
    throw InvalidInput("MotionFilter: a measurement of " + std::to_string(z.size()) + " joints for a filter of " +
                       std::to_string(n_));
  if (!z.allFinite() || !R.allFinite() || !std::isfinite(time_s))
    throw InvalidInput("MotionFilter: the measurement, its covariance and its time must be finite");
}

void MotionFilter::start_at(double time_s, const Eigen::VectorXd& x, const Eigen::MatrixXd& P) {
  check(time_s, x, P);
  start(time_s, x, P);  // the velocity as unknown as at any start: the first turn may come at once
}

void MotionFilter::combine() {
  x_.setZero();
  for (std::size_t j = 0; j < models_.size(); ++j) x_ += mu_[static_cast<Eigen::Index>(j)] * models_[j].x;
  P_.setZero();
  for (std::size_t j = 0; j < models_.size(); ++j) {
    const Eigen::VectorXd d = models_[j].x - x_;
    P_ += mu_[static_cast<Eigen::Index>(j)] * (models_[j].P + d * d.transpose());
  }
}

Eigen::VectorXd MotionFilter::predict(double time_s) const {
  const double dt = std::max(0.0, time_s - t_);
  return x_.head(n_) + dt * x_.tail(n_);
}

void MotionFilter::update(double time_s, const Eigen::VectorXd& z, const Eigen::MatrixXd& R) {
  check(time_s, z, R);
  if (!started_ || time_s < t_) {
    start(time_s, z, R);
    return;
  }
  const double dt = time_s - t_;
  const Eigen::Index k = static_cast<Eigen::Index>(models_.size());
  // IMM mixing: each model starts from the others' estimates weighted by the chance that the
  // stage switched between them since the last frame.
  Eigen::MatrixXd transition = Eigen::MatrixXd::Identity(k, k);
  if (k > 1) {
    const double p = 1.0 - std::exp(-options_.switch_rate_hz * dt);
    transition << 1 - p, p, p, 1 - p;
  }
  const Eigen::VectorXd c = transition.transpose() * mu_;  // predicted model probabilities
  std::vector<Model> mixed = models_;
  for (Eigen::Index j = 0; j < k; ++j) {
    if (!(c[j] > 0)) continue;
    Eigen::VectorXd x0 = Eigen::VectorXd::Zero(2 * n_);
    for (Eigen::Index i = 0; i < k; ++i) x0 += transition(i, j) * mu_[i] / c[j] * models_[i].x;
    Eigen::MatrixXd P0 = Eigen::MatrixXd::Zero(2 * n_, 2 * n_);
    for (Eigen::Index i = 0; i < k; ++i) {
      const Eigen::VectorXd d = models_[i].x - x0;
      P0 += transition(i, j) * mu_[i] / c[j] * (models_[i].P + d * d.transpose());
    }
    mixed[j].x = x0;
    mixed[j].P = P0;
  }
  Eigen::MatrixXd F_turning = Eigen::MatrixXd::Identity(2 * n_, 2 * n_);
  F_turning.topRightCorner(n_, n_).diagonal().setConstant(dt);
  Eigen::MatrixXd F_rest = Eigen::MatrixXd::Zero(2 * n_, 2 * n_);
  F_rest.topLeftCorner(n_, n_).setIdentity();  // the velocity is zero at rest
  Eigen::VectorXd log_likelihood(k);
  double worst_mahalanobis2 = 0;
  bool failed = false;
  for (Eigen::Index j = 0; j < k; ++j) {
    Model& m = mixed[j];
    // Predict: x <- F x, P <- F P F^T + Q (white acceleration over dt, per joint; at rest a
    // random walk of the position).
    const Eigen::MatrixXd& F = m.at_rest ? F_rest : F_turning;
    Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(2 * n_, 2 * n_);
    for (int i = 0; i < n_; ++i) {
      const double q = m.density[i];
      if (m.at_rest) {
        Q(i, i) = q * dt;
        continue;
      }
      Q(i, i) = q * dt * dt * dt / 3;
      Q(i, n_ + i) = Q(n_ + i, i) = q * dt * dt / 2;
      Q(n_ + i, n_ + i) = q * dt;
    }
    const Eigen::VectorXd x = F * m.x;
    const Eigen::MatrixXd P = F * m.P * F.transpose() + Q;
    // Update with the position measurement.
    const Eigen::VectorXd innovation = z - x.head(n_);
    const Eigen::MatrixXd S = P.topLeftCorner(n_, n_) + R;
    const Eigen::LDLT<Eigen::MatrixXd> S_ldlt(S);
    if (S_ldlt.info() != Eigen::Success || !S_ldlt.isPositive()) {
      failed = true;
      break;
    }
    const double mahalanobis2 = innovation.dot(S_ldlt.solve(innovation));
    // The turning model (the widest) decides whether the frame is beyond any motion allowed.
    if (j == 0) worst_mahalanobis2 = mahalanobis2;
    log_likelihood[j] = -0.5 * (mahalanobis2 + S_ldlt.vectorD().array().log().sum());
    const Eigen::MatrixXd K = S_ldlt.solve(P.leftCols(n_).transpose()).transpose();  // P H^T S^-1
    m.x = x + K * innovation;
    // Joseph form keeps P symmetric and positive through rounding.
    Eigen::MatrixXd I_KH = Eigen::MatrixXd::Identity(2 * n_, 2 * n_);
    I_KH.leftCols(n_) -= K;
    m.P = I_KH * P * I_KH.transpose() + K * R * K.transpose();
  }
  const bool beyond = worst_mahalanobis2 > options_.restart_sigma * options_.restart_sigma;
  if (beyond && !failed && set_aside_in_a_row_ + 1 < options_.restart_after) {
    ++set_aside_in_a_row_;
    ++set_aside_;
    return;
  }
  set_aside_in_a_row_ = 0;
  if (failed || beyond) {
    start(time_s, z, R);
    ++restarts_;
    return;
  }
  // Each model's probability: its prediction's likelihood of this frame (in logs, for frames far out).
  Eigen::VectorXd w(k);
  const double top = log_likelihood.maxCoeff();
  for (Eigen::Index j = 0; j < k; ++j) w[j] = c[j] * std::exp(log_likelihood[j] - top);
  // Neither model may vanish: the switch to it must stay possible within a frame.
  mu_ = (w / w.sum()).cwiseMax(1e-6);
  mu_ /= mu_.sum();
  models_ = std::move(mixed);
  combine();
  t_ = time_s;
}

}  // namespace semtwin::live
