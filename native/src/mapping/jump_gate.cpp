#include "mapping/jump_gate.hpp"

namespace semtwin::mapping {

JumpGate::Verdict JumpGate::check(const Eigen::Isometry3d& last, const Eigen::Isometry3d& now, bool measured,
                                  const JumpLimits& limits) {
  const double jump_mm = (now.translation() - last.translation()).norm();
  const double jump_deg = geometry::rotation_angle_deg(last.linear(), now.linear());
  if (measured && (jump_mm > limits.max_mm || jump_deg > limits.max_deg)) {
    const geometry::Pose candidate{now.linear(), now.translation()};
    const bool agrees = candidate_ && (candidate_->t - candidate.t).norm() < limits.max_mm / 3 &&
                        geometry::rotation_angle_deg(candidate_->R, candidate.R) < limits.max_deg / 3;
    votes_ = agrees ? votes_ + 1 : 1;
    candidate_ = candidate;
    if (votes_ < limits.confirmations) return {false, jump_mm, jump_deg};
  }
  reset();
  return {true, jump_mm, jump_deg};
}

void JumpGate::reset() {
  candidate_.reset();
  votes_ = 0;
}

}  // namespace semtwin::mapping
