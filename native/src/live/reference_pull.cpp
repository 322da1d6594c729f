#include "live/reference_pull.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <utility>

#include "core/error.hpp"

namespace semtwin::live {

namespace {

double within_half_turn(double d) { return std::remainder(d, 360.0); }

Eigen::VectorXd difference(const Eigen::VectorXd& a, const Eigen::VectorXd& b, const std::vector<bool>& wraps) {
  Eigen::VectorXd d = a - b;
  for (Eigen::Index i = 0; i < d.size(); ++i)
    if (wraps[static_cast<std::size_t>(i)]) d[i] = within_half_turn(d[i]);
  return d;
}

}  // namespace

ReferencePull::ReferencePull(const Eigen::MatrixXd& pull, std::vector<bool> wraps) : wraps_(std::move(wraps)) {
  if (pull.rows() != pull.cols() || pull.rows() == 0 || static_cast<std::size_t>(pull.rows()) != wraps_.size())
    throw InvalidInput("ReferencePull: a square matrix with one row per joint is needed");
  if (!pull.allFinite()) throw InvalidInput("ReferencePull: the pull matrix is not finite");
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(Eigen::MatrixXd::Identity(pull.rows(), pull.cols()) - pull);
  if (!lu.isInvertible()) throw InvalidInput("ReferencePull: I - A is singular (a pull of 1 or more)");
  pull_ = pull;
  pull_times_inverse_ = pull * lu.inverse();
}

Eigen::VectorXd ReferencePull::corrected(const Eigen::VectorXd& measured, const Eigen::VectorXd& reference,
                                         double max_offset) const {
  if (!known()) return measured;
  if (measured.size() != pull_.rows() || reference.size() != pull_.rows())
    throw InvalidInput("ReferencePull::corrected: " + std::to_string(measured.size()) + " and " +
                       std::to_string(reference.size()) + " joints for a pull of " + std::to_string(pull_.rows()));
  const Eigen::VectorXd offset = difference(reference, measured, wraps_).cwiseMax(-max_offset).cwiseMin(max_offset);
  return measured - pull_times_inverse_ * offset;
}

Eigen::VectorXd pull_column(const Eigen::VectorXd& mapped_plus, const Eigen::VectorXd& mapped_minus, double delta,
                            const std::vector<bool>& wraps) {
  if (mapped_plus.size() != mapped_minus.size() || static_cast<std::size_t>(mapped_plus.size()) != wraps.size())
    throw InvalidInput("pull_column: the two mappings and the wraps must have one entry per joint");
  if (!(delta > 0)) throw InvalidInput("pull_column: delta must be positive");
  return difference(mapped_plus, mapped_minus, wraps) / (2 * delta);
}

}  // namespace semtwin::live
