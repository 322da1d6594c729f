#include "control/step_camera_estimate.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <string>
#include <utility>

#include "core/error.hpp"

namespace semtwin::control {
namespace {

bool usable(double v) { return std::isfinite(v) && v >= 0; }

}  // namespace

StepCameraEstimate::StepCameraEstimate(const Eigen::VectorXd& q, const Eigen::VectorXd& variance,
                                       std::vector<bool> wraps, const std::vector<DriveErrorModel>& drives,
                                       double depth_bias_sigma_mm, double t_s)
    : n_(q.size()),
      counted_(q),
      wraps_(std::move(wraps)),
      drives_(drives),
      bias_variance_(depth_bias_sigma_mm * depth_bias_sigma_mm),
      t_s_(t_s) {
  if (!(depth_bias_sigma_mm > 0) || !std::isfinite(depth_bias_sigma_mm))
    throw InvalidInput("StepCameraEstimate: the depth bias' sigma must be positive");
  if (wraps_.size() != static_cast<std::size_t>(n_) || drives_.size() != static_cast<std::size_t>(n_))
    throw InvalidInput("StepCameraEstimate: one wrap flag and one drive per joint");
  if (!q.allFinite() || !std::isfinite(t_s)) throw InvalidInput("StepCameraEstimate: the start is not finite");
  check_size(variance, "variance");
  for (const DriveErrorModel& d : drives_)
    if (!usable(d.travel_error) || !usable(d.reversal) || !usable(d.reversal_sigma) ||
        !usable(d.random_travel_error) || !usable(d.drift_per_s))
      throw InvalidInput("StepCameraEstimate: a drive's errors must be finite and not negative");
  forward_ = backward_ = Eigen::VectorXd::Zero(n_);
  x_ = Eigen::VectorXd::Zero(states());
  P_ = Eigen::MatrixXd::Zero(states(), states());
  for (Eigen::Index k = 0; k < n_; ++k) {
    const DriveErrorModel& d = drives_[static_cast<std::size_t>(k)];
    const double travel = d.travel_error * d.travel_error;
    P_(k, k) = variance[k];
    const Eigen::Index f = block(kForward) + k, b = block(kBackward) + k, h = block(kHalfBand) + k;
    P_(f, f) = P_(b, b) = travel;
    if (d.same_both_ways) P_(f, b) = P_(b, f) = travel;
    x_[h] = d.reversal;
    P_(h, h) = d.reversal_sigma * d.reversal_sigma;
    P_(block(kDrift) + k, block(kDrift) + k) = d.drift_per_s * d.drift_per_s;
    // Where in its dead band the carriage starts is not known: uniform over it.
    P_(block(kPlay) + k, block(kPlay) + k) = d.reversal * d.reversal / 3.0;
  }
  P_(bias_index(), bias_index()) = bias_variance_;
  P_(offset_index(), offset_index()) = bias_variance_;
}

void StepCameraEstimate::check_size(const Eigen::VectorXd& v, const char* what) const {
  if (v.size() != n_)
    throw InvalidInput(std::string("StepCameraEstimate: ") + what + " has " + std::to_string(v.size()) +
                       " entries for " + std::to_string(n_) + " joints");
  if (!v.allFinite()) throw InvalidInput(std::string("StepCameraEstimate: ") + what + " is not finite");
}

void StepCameraEstimate::check_measurement(const Eigen::VectorXd& z, const Eigen::MatrixXd& noise,
                                           const Eigen::VectorXd& g) const {
  check_size(z, "measurement");
  check_size(g, "depth direction");
  if (noise.rows() != n_ || noise.cols() != n_ || !noise.allFinite())
    throw InvalidInput("StepCameraEstimate: the noise covariance must be a finite " + std::to_string(n_) + " x " +
                       std::to_string(n_) + " matrix");
  if (!noise.isApprox(noise.transpose(), 1e-9) || Eigen::LLT<Eigen::MatrixXd>(noise).info() != Eigen::Success)
    throw InvalidInput("StepCameraEstimate: the noise covariance is not symmetric positive definite");
}

Eigen::MatrixXd StepCameraEstimate::observation() const {
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n_, states());
  for (Eigen::Index k = 0; k < n_; ++k) {
    H(k, k) = 1;
    H(k, block(kForward) + k) = forward_[k];
    H(k, block(kBackward) + k) = backward_[k];
    H(k, block(kPlay) + k) = 1;
  }
  return H;
}

Eigen::VectorXd StepCameraEstimate::joints() const { return counted_ + observation() * x_; }

Eigen::VectorXd StepCameraEstimate::sigma() const {
  const Eigen::MatrixXd H = observation();
  return (H * P_ * H.transpose()).diagonal().cwiseMax(0.0).cwiseSqrt();
}

double StepCameraEstimate::depth_bias_sigma_mm() const {
  return std::sqrt(std::max(P_(bias_index(), bias_index()), 0.0));
}

Eigen::VectorXd StepCameraEstimate::travel_for(const Eigen::VectorXd& change) const {
  check_size(change, "change");
  Eigen::VectorXd t = Eigen::VectorXd::Zero(n_);
  for (Eigen::Index k = 0; k < n_; ++k) {
    const double c = change[k];
    if (c == 0) continue;
    const double half = std::max(x_[block(kHalfBand) + k], 0.0),
                 play = std::min(std::max(x_[block(kPlay) + k], -half), half);
    // Forwards the carriage moves once the motor is h ahead of it (play -h), backwards h behind.
    const double take_up = c > 0 ? play + half : play - half;
    const double gain = 1 + x_[block(c > 0 ? kForward : kBackward) + k];
    t[k] = take_up + c / (gain > 0.5 ? gain : 1.0);
  }
  return t;
}

void StepCameraEstimate::advance_to(double t_s) {
  if (!std::isfinite(t_s)) throw InvalidInput("StepCameraEstimate: the clock is not finite");
  const double dt = t_s - t_s_;
  if (dt <= 0) return;
  // o += d dt: P = F P F^T with F the identity plus dt in the (o, d) blocks.
  Eigen::MatrixXd F = Eigen::MatrixXd::Identity(P_.rows(), P_.cols());
  F.block(block(kOffset), block(kDrift), n_, n_) = dt * Eigen::MatrixXd::Identity(n_, n_);
  x_ = F * x_;
  P_ = F * P_ * F.transpose();
  t_s_ = t_s;
}

void StepCameraEstimate::carry(const Eigen::VectorXd& travel) {
  check_size(travel, "travel");
  for (Eigen::Index k = 0; k < n_; ++k) {
    const double t = travel[k];
    if (t == 0) continue;
    counted_[k] += t;
    (t > 0 ? forward_ : backward_)[k] += t;
    // The play: p - t held within [-h, h]. Its row of the Jacobian is that of the branch taken.
    const Eigen::Index p = block(kPlay) + k, h = block(kHalfBand) + k;
    const double free = x_[p] - t, half = std::max(x_[h], 0.0);
    Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(P_.cols());
    if (free < -half) {
      x_[p] = -half;
      row[h] = -1;
    } else if (free > half) {
      x_[p] = half;
      row[h] = 1;
    } else {
      x_[p] = free;
      row[p] = 1;
    }
    // P = F P F^T with F the identity but for p's row.
    const Eigen::RowVectorXd fp = row * P_;
    const double pp = fp.dot(row);
    P_.row(p) = fp;
    P_.col(p) = fp.transpose();
    P_(p, p) = pp;
    const double random = drives_[static_cast<std::size_t>(k)].random_travel_error * t;
    P_(k, k) += random * random;
  }
}

void StepCameraEstimate::let_depth_bias_change() {
  const Eigen::Index b = bias_index();
  x_[b] = 0;
  P_.row(b).setZero();
  P_.col(b).setZero();
  P_(b, b) = kUnknownBiasMm * kUnknownBiasMm;
}

void StepCameraEstimate::fuse(const Eigen::VectorXd& z, const Eigen::MatrixXd& R, const Eigen::VectorXd& g,
                              const Eigen::VectorXd& translation_depth) {
  check_measurement(z, R, g);
  if (translation_depth.size() != 0) check_size(translation_depth, "translation depth");
  Eigen::MatrixXd H = observation();
  H.col(bias_index()) = g;
  if (translation_depth.size() != 0) H.col(offset_index()) = translation_depth;
  Eigen::VectorXd innovation = z - counted_ - H * x_;
  for (Eigen::Index k = 0; k < n_; ++k)
    if (wraps_[static_cast<std::size_t>(k)]) innovation[k] = std::remainder(innovation[k], 360.0);
  const Eigen::MatrixXd S = H * P_ * H.transpose() + R;
  const Eigen::MatrixXd gain = S.ldlt().solve(H * P_).transpose();  // P H^T S^-1
  x_ += gain * innovation;
  // Joseph form: P stays symmetric and positive through rounding.
  const Eigen::MatrixXd I_KH = Eigen::MatrixXd::Identity(P_.rows(), P_.cols()) - gain * H;
  P_ = I_KH * P_ * I_KH.transpose() + gain * R * gain.transpose();
}

void StepCameraEstimate::restart(const Eigen::VectorXd& z, const Eigen::VectorXd& sigma) {
  check_size(z, "measurement");
  check_size(sigma, "sigma");
  Eigen::VectorXd shift = z - joints();
  for (Eigen::Index k = 0; k < n_; ++k)
    if (wraps_[static_cast<std::size_t>(k)]) shift[k] = std::remainder(shift[k], 360.0);
  x_.head(n_) += shift;
  x_[bias_index()] = 0;
  P_.topRows(n_).setZero();
  P_.leftCols(n_).setZero();
  P_.topLeftCorner(n_, n_) = sigma.cwiseProduct(sigma).asDiagonal();
  P_.row(bias_index()).setZero();
  P_.col(bias_index()).setZero();
  P_(bias_index(), bias_index()) = bias_variance_;
}

}  // namespace semtwin::control
