#include "live/reference_pull_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/error.hpp"

namespace semtwin::live {

PullCalibration::PullCalibration(const KinematicTree& tree, const Configuration& q, std::vector<int> solved,
                                 GrayImage frame, double delta_deg)
    : solved_(std::move(solved)), frame_(std::move(frame)), delta_(delta_deg) {
  if (frame_.empty()) throw InvalidInput("PullCalibration: the frame is empty");
  if (!(delta_deg > 0 && delta_deg <= 10)) throw InvalidInput("PullCalibration: delta must be within (0, 10] degrees");
  for (std::size_t k = 0; k < solved_.size(); ++k) {
    const Joint& j = tree.joint(solved_[k]);
    wraps_.push_back(j.wraps);
    if (j.type != JointType::Revolute) continue;
    for (double sign : {1.0, -1.0}) {
      Configuration c = q;
      c[solved_[k]] += sign * delta_deg;
      // A joint at its limit is measured on one side only (the other side's offset is then 0).
      if (!j.wraps) c[solved_[k]] = std::clamp(c[solved_[k]], j.lower, j.upper);
      plan_.push_back(tree.wrapped(c));
    }
    measured_.push_back(static_cast<int>(k));
  }
  mapped_.resize(plan_.size());
}

void PullCalibration::record(const std::optional<Configuration>& mapped) {
  if (done()) throw InvalidInput("PullCalibration::record: every reference is recorded");
  mapped_[step_++] = mapped;
}

ReferencePull PullCalibration::result() const {
  if (!done() || measured_.empty()) return {};
  const Eigen::Index n = static_cast<Eigen::Index>(solved_.size());
  Eigen::MatrixXd pull = Eigen::MatrixXd::Zero(n, n);
  auto solved_values = [&](const Configuration& c) {
    Eigen::VectorXd v(n);
    for (Eigen::Index i = 0; i < n; ++i) v[i] = c[solved_[static_cast<std::size_t>(i)]];
    return v;
  };
  for (std::size_t m = 0; m < measured_.size(); ++m) {
    const auto& plus = mapped_[2 * m];
    const auto& minus = mapped_[2 * m + 1];
    if (!plus || !minus) return {};
    const int k = measured_[m];
    const double span = plan_[2 * m][solved_[k]] - plan_[2 * m + 1][solved_[k]];  // 2 delta, less at a limit
    const double wrapped_span = wraps_[static_cast<std::size_t>(k)] ? std::remainder(span, 360.0) : span;
    if (!(std::abs(wrapped_span) > 1e-9)) continue;
    pull.col(k) = pull_column(solved_values(*plus), solved_values(*minus), wrapped_span / 2, wraps_);
  }
  try {
    return ReferencePull(pull, wraps_);
  } catch (const InvalidInput&) {
    return {};  // a pull of 1 or more: not a pull this model describes
  }
}

}  // namespace semtwin::live
