#include "kinematics/inverse_kinematics.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "core/error.hpp"

namespace semtwin {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

// Position error (mm) and rotation error (rotation vector, rad) from `reached` to `target`.
Eigen::Matrix<double, 6, 1> pose_error(const Eigen::Isometry3d& target, const Eigen::Isometry3d& reached) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = target.translation() - reached.translation();
  const Eigen::AngleAxisd aa(target.linear() * reached.linear().transpose());
  e.tail<3>() = aa.axis() * aa.angle();
  return e;
}

struct Attempt {
  Configuration q;
  double cost = 0;
  int iterations = 0;
  bool converged = false;
};

Attempt descend(const KinematicTree& tree, const std::string& frame, const Eigen::Isometry3d& target,
                const std::vector<int>& joints, Configuration q, const InverseKinematicsOptions& opt) {
  const double w = opt.length_scale_mm;
  auto weighted_error = [&](const Configuration& c) {
    Eigen::Matrix<double, 6, 1> e = pose_error(target, tree.chamber_from_frame(frame, c));
    e.tail<3>() *= w;
    return e;
  };
  auto clamp_into_limits = [&](Configuration& c) {
    for (int j : joints) {
      const Joint& jt = tree.joint(j);
      if (!jt.wraps) c[j] = std::clamp(c[j], jt.lower, jt.upper);
    }
  };
  clamp_into_limits(q);
  Eigen::Matrix<double, 6, 1> e = weighted_error(q);
  double cost = e.squaredNorm();
  double damping = 1e-6;
  Attempt a{q, cost, 0, false};
  for (int it = 0; it < opt.max_iterations; ++it) {
    a.iterations = it + 1;
    Eigen::Matrix<double, 6, Eigen::Dynamic> jac = tree.frame_jacobian(frame, q, joints);
    jac.bottomRows<3>() *= w;
    const Eigen::MatrixXd jtj = jac.transpose() * jac;
    const Eigen::VectorXd jte = jac.transpose() * e;
    bool improved = false;
    for (int tries = 0; tries < 30 && !improved; ++tries) {
      Eigen::MatrixXd lhs = jtj;
      lhs.diagonal().array() += damping * (1.0 + jtj.diagonal().array());
      const Eigen::VectorXd delta = lhs.ldlt().solve(jte);
      Configuration trial = q;
      for (std::size_t k = 0; k < joints.size(); ++k) trial[joints[k]] += delta[k];
      clamp_into_limits(trial);
      const Eigen::Matrix<double, 6, 1> e_trial = weighted_error(trial);
      const double cost_trial = e_trial.squaredNorm();
      if (cost_trial <= cost) {
        // Converged when the update no longer moves the frame by more than the tolerance.
        const bool tiny = std::sqrt(std::abs(cost - cost_trial)) < opt.tolerance_mm ||
                          (trial - q).cwiseAbs().maxCoeff() < 1e-12;
        q = trial;
        e = e_trial;
        cost = cost_trial;
        damping = std::max(damping / 10, 1e-12);
        improved = true;
        if (tiny) return {q, cost, it + 1, true};
      } else {
        damping *= 10;
      }
    }
    a = {q, cost, it + 1, false};
    if (!improved) {  // no step lowers the cost: a (constrained) minimum
      a.converged = true;
      return a;
    }
  }
  return a;
}

}  // namespace

InverseKinematicsResult solve_inverse_kinematics(const KinematicTree& tree, const std::string& frame,
                                                 const Eigen::Isometry3d& chamber_from_target,
                                                 const std::vector<std::string>& joint_names,
                                                 const Configuration& seed,
                                                 const InverseKinematicsOptions& options) {
  if (joint_names.empty()) throw InvalidInput("inverse kinematics needs at least one joint to solve for");
  if (!chamber_from_target.matrix().allFinite()) throw InvalidInput("inverse kinematics: the target pose is not finite");
  tree.check_limits(seed);
  std::vector<int> joints;
  for (const std::string& n : joint_names) joints.push_back(tree.joint_index(n));

  // Full-turn joints have several basins; start from each quadrant as well as from the seed.
  std::vector<Configuration> starts{seed};
  for (int j : joints)
    if (tree.joint(j).wraps) {
      const std::size_t n = starts.size();
      for (std::size_t s = 0; s < n; ++s)
        for (double turn : {90.0, 180.0, 270.0}) {
          Configuration c = starts[s];
          c[j] += turn;
          starts.push_back(c);
        }
    }

  Attempt best;
  best.cost = std::numeric_limits<double>::infinity();
  for (const Configuration& start : starts) {
    Attempt a = descend(tree, frame, chamber_from_target, joints, start, options);
    if (a.cost < best.cost) best = a;
  }

  InverseKinematicsResult r;
  r.q = options.quantise ? tree.quantised(best.q) : tree.wrapped(best.q);
  r.iterations = best.iterations;
  r.converged = best.converged;
  const Eigen::Matrix<double, 6, 1> e = pose_error(chamber_from_target, tree.chamber_from_frame(frame, r.q));
  r.position_error_mm = e.head<3>().norm();
  r.rotation_error_deg = e.tail<3>().norm() * kRadToDeg;
  for (int j : joints) {
    const Joint& jt = tree.joint(j);
    if (!jt.wraps && (r.q[j] <= jt.lower + jt.step / 2 || r.q[j] >= jt.upper - jt.step / 2))
      r.at_limit.push_back(jt.name);
  }
  return r;
}

}  // namespace semtwin
