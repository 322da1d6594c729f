#include "control/camera_noise_scale.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "core/error.hpp"

namespace semtwin::control {

CameraNoiseScale::CameraNoiseScale(std::vector<bool> prismatic, double min_scale, int warm_up)
    : prismatic_(std::move(prismatic)), min_scale_(min_scale), warm_up_(warm_up) {
  if (!(min_scale > 0 && min_scale <= 1) || warm_up < 1)
    throw InvalidInput("CameraNoiseScale: min_scale must be in (0, 1] and warm_up at least 1");
}

Eigen::MatrixXd CameraNoiseScale::across(const Eigen::VectorXd& g) const {
  const Eigen::Index n = static_cast<Eigen::Index>(prismatic_.size());
  if (g.size() != n || !g.allFinite()) throw InvalidInput("CameraNoiseScale: expected " + std::to_string(n) + " joints");
  Eigen::VectorXd t = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index k = 0; k < n; ++k)
    if (prismatic_[static_cast<std::size_t>(k)]) {
      t[k] = g[k];
      Q(k, k) = 1;
    }
  if (t.norm() > 0) {
    t.normalize();
    Q -= t * t.transpose();
  }
  return Q;
}

void CameraNoiseScale::observe(const Eigen::VectorXd& d, const Eigen::MatrixXd& R, const Eigen::MatrixXd& P,
                               const Eigen::VectorXd& g) {
  const Eigen::MatrixXd Q = across(g);
  const Eigen::Index n = Q.rows();
  if (d.size() != n || R.rows() != n || R.cols() != n || P.rows() != n || P.cols() != n)
    throw InvalidInput("CameraNoiseScale: expected " + std::to_string(n) + " joints");
  if (!d.allFinite() || !R.allFinite() || !P.allFinite()) throw InvalidInput("CameraNoiseScale: not finite");
  observed_ += (Q * d).squaredNorm();
  of_estimate_ += (Q * P * Q).trace();
  of_noise_ += (Q * R * Q).trace();
  ++count_;
}

double CameraNoiseScale::scale() const {
  if (count_ < warm_up_ || !(of_noise_ > 0)) return 1.0;
  return std::clamp((observed_ - of_estimate_) / of_noise_, min_scale_, 1.0);
}

Eigen::MatrixXd CameraNoiseScale::scaled(const Eigen::MatrixXd& R, const Eigen::VectorXd& g) const {
  const Eigen::MatrixXd Q = across(g);
  if (R.rows() != Q.rows() || R.cols() != Q.cols()) throw InvalidInput("CameraNoiseScale: wrong size");
  // T = (I - Q) + sqrt(s) Q: along g and on the rotations unchanged, across g shrunk.
  const Eigen::MatrixXd T = Eigen::MatrixXd::Identity(Q.rows(), Q.cols()) - Q + std::sqrt(scale()) * Q;
  return T * R * T.transpose();
}

}  // namespace semtwin::control
