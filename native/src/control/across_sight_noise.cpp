#include "control/across_sight_noise.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "core/error.hpp"

namespace semtwin::control {

AcrossSightNoise::AcrossSightNoise(std::vector<bool> prismatic, double floor_mm, double prior_weight,
                                   double forgetting, double floor)
    : prismatic_(std::move(prismatic)),
      forgetting_(forgetting),
      floor_(floor),
      floor_mm_(floor_mm),
      sum_ratio_(prior_weight),
      sum_weight_(prior_weight) {
  if (!(prior_weight > 0) || !std::isfinite(prior_weight))
    throw InvalidInput("AcrossSightNoise: the prior's weight must be positive");
  if (!(forgetting > 0 && forgetting <= 1)) throw InvalidInput("AcrossSightNoise: forgetting must be in (0, 1]");
  if (!(floor > 0 && floor <= 1)) throw InvalidInput("AcrossSightNoise: the floor must be in (0, 1]");
  if (!(floor_mm >= 0) || !std::isfinite(floor_mm))
    throw InvalidInput("AcrossSightNoise: the floor in mm must be finite and not negative");
}

void AcrossSightNoise::check(const Eigen::MatrixXd& c, const Eigen::VectorXd& g) const {
  const Eigen::Index n = static_cast<Eigen::Index>(prismatic_.size());
  if (c.rows() != n || c.cols() != n || g.size() != n || !c.allFinite() || !g.allFinite())
    throw InvalidInput("AcrossSightNoise: expected a finite " + std::to_string(n) + " x " + std::to_string(n) +
                       " covariance and " + std::to_string(n) + " joints");
}

bool AcrossSightNoise::across(const Eigen::VectorXd& g, Eigen::MatrixXd* Q) const {
  const Eigen::Index n = g.size();
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n), t = Eigen::VectorXd::Zero(n);
  for (Eigen::Index k = 0; k < n; ++k)
    if (prismatic_[static_cast<std::size_t>(k)]) u[k] = g[k], t[k] = 1;
  if (!(u.norm() > 0)) return false;
  u.normalize();
  *Q = Eigen::MatrixXd(t.asDiagonal()) - u * u.transpose();
  return true;
}

void AcrossSightNoise::add(const Eigen::VectorXd& d, const Eigen::MatrixXd& claimed, const Eigen::VectorXd& g) {
  check(claimed, g);
  if (d.size() != g.size() || !d.allFinite()) throw InvalidInput("AcrossSightNoise: the disagreement is not finite");
  Eigen::MatrixXd Q;
  if (!across(g, &Q)) return;
  const double claim = (Q * claimed * Q).trace();
  if (!(claim > 0)) return;
  const double ratio = std::min(1.0, (Q * d).squaredNorm() / claim);
  sum_ratio_ = forgetting_ * sum_ratio_ + ratio;
  sum_weight_ = forgetting_ * sum_weight_ + 1;
  ++count_;
}

double AcrossSightNoise::scale() const {
  return std::max(floor_, sum_ratio_ / sum_weight_);
}

Eigen::MatrixXd AcrossSightNoise::scaled(const Eigen::MatrixXd& claimed, const Eigen::VectorXd& g) const {
  check(claimed, g);
  Eigen::MatrixXd Q;
  if (!across(g, &Q)) return claimed;
  const Eigen::MatrixXd D = Eigen::MatrixXd::Identity(g.size(), g.size()) - (1 - std::sqrt(scale())) * Q;
  return D * claimed * D.transpose() + floor_mm_ * floor_mm_ * Q;
}

}  // namespace semtwin::control
