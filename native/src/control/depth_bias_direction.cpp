#include "control/depth_bias_direction.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <string>
#include <utility>

#include "core/error.hpp"

namespace semtwin::control {

DepthBiasDirection::DepthBiasDirection(std::vector<bool> prismatic, double lambda_mm2)
    : prismatic_(std::move(prismatic)), lambda_(lambda_mm2) {
  if (!(lambda_mm2 > 0) || !std::isfinite(lambda_mm2))
    throw InvalidInput("DepthBiasDirection: the prior's weight must be positive");
  sum_excess_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(prismatic_.size()));
}

void DepthBiasDirection::add(const Eigen::VectorXd& d, const Eigen::VectorXd& g0) {
  const Eigen::Index n = sum_excess_.size();
  if (d.size() != n || g0.size() != n)
    throw InvalidInput("DepthBiasDirection: expected " + std::to_string(n) + " joints");
  if (!d.allFinite() || !g0.allFinite()) throw InvalidInput("DepthBiasDirection: not finite");
  double dg = 0, gg = 0;
  for (Eigen::Index k = 0; k < n; ++k)
    if (prismatic_[static_cast<std::size_t>(k)]) {
      dg += d[k] * g0[k];
      gg += g0[k] * g0[k];
    }
  if (!(gg > 0)) return;
  const double l = dg / gg;  // mm of depth
  sum_excess_ += l * d - l * l * g0;
  sum_l2_ += l * l;
  ++count_;
}

Eigen::VectorXd DepthBiasDirection::direction(const Eigen::VectorXd& g0) const {
  if (g0.size() != sum_excess_.size()) throw InvalidInput("DepthBiasDirection: wrong size");
  return g0 + sum_excess_ / (sum_l2_ + lambda_);
}

Eigen::MatrixXd DepthBiasDirection::aimed_noise(const Eigen::MatrixXd& noise, const Eigen::VectorXd& g) const {
  const Eigen::Index n = sum_excess_.size();
  if (noise.rows() != n || noise.cols() != n || g.size() != n || !noise.allFinite() || !g.allFinite())
    throw InvalidInput("DepthBiasDirection: expected a finite " + std::to_string(n) + " x " + std::to_string(n) +
                       " covariance and " + std::to_string(n) + " joints");
  std::vector<Eigen::Index> t;  // the translations
  for (Eigen::Index k = 0; k < n; ++k)
    if (prismatic_[static_cast<std::size_t>(k)]) t.push_back(k);
  const Eigen::Index m = static_cast<Eigen::Index>(t.size());
  Eigen::MatrixXd out = noise;
  if (m < 2) return out;
  Eigen::MatrixXd S(m, m);
  Eigen::VectorXd b(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    b[i] = g[t[i]];
    for (Eigen::Index j = 0; j < m; ++j) S(i, j) = noise(t[i], t[j]);
  }
  if (!(b.norm() > 0)) return out;
  b.normalize();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(S);
  if (eig.info() != Eigen::Success) return out;
  Eigen::VectorXd a = eig.eigenvectors().col(m - 1);  // the long axis
  if (a.dot(b) < 0) a = -a;
  // The rotation in the plane of a and b that takes a to b: I + K + K^2 / (1 + c), K = b a^T - a b^T.
  const double c = a.dot(b);
  const Eigen::MatrixXd K = b * a.transpose() - a * b.transpose();
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(m, m) + K + K * K / (1 + c);
  const Eigen::MatrixXd turned = R * S * R.transpose();
  for (Eigen::Index k = 0; k < n; ++k)  // a translation's couplings with the other joints: none
    if (!prismatic_[static_cast<std::size_t>(k)])
      for (Eigen::Index i : t) out(k, i) = out(i, k) = 0;
  for (Eigen::Index i = 0; i < m; ++i)
    for (Eigen::Index j = 0; j < m; ++j) out(t[i], t[j]) = turned(i, j);
  return out;
}

}  // namespace semtwin::control
