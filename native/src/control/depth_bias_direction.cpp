#include "control/depth_bias_direction.hpp"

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

}  // namespace semtwin::control
