// Pose refinement: Levenberg-Marquardt on the reprojection error in (ideal) pixels,
//   min over (R, t) of sum_i rho(|K (R X_i + t) / z - x_i|^2),
// with the pose perturbed on the left (R <- exp(w) R, t <- exp(w) t + v), an optional robust loss
// (Huber or Cauchy, by iteratively re-weighted least squares) and, at the optimum, the 6x6
// covariance sigma^2 (J^T W J)^-1 with sigma^2 = sum w_i r_i^2 / (2N - 6) estimated from the fit.
#pragma once

#include <Eigen/Core>

#include "geometry/camera.hpp"
#include "geometry/pose.hpp"

namespace semtwin::geometry {

enum class Loss { squared, huber, cauchy };

struct RefineOptions {
  int max_iterations = 50;
  Loss loss = Loss::squared;
  double loss_scale_px = 1.0;   // residual norm where the robust loss starts to discount
  double step_tolerance = 1e-10;  // stop when |w| (rad) and |v| / |t| fall below this,
  double cost_tolerance = 1e-10;  // or when the cost can fall by no more than this fraction
  // When the Gauss-Newton step's predicted decrease is below this fraction of the cost (but above
  // cost_tolerance), the step is taken as the last one: the cost alone is checked at the new pose
  // (no new Jacobian), and the covariance comes from the Jacobian one step before. Near the
  // optimum the step left after it is of the order of this fraction squared. 0: off.
  double last_step_tolerance = 0;
  bool covariance = true;         // false: leave it to detail::pose_covariance (normal_matrix is kept)
};

struct RefinedPose {
  Pose pose;                    // camera_from_marker
  double rms_px = 0;            // sqrt(mean |r_i|^2) over all points (unweighted)
  Eigen::VectorXd errors_px;    // |r_i| per point
  // Covariance of (rotation vector about the camera axes in degrees, t in mm), in that order:
  // the rotation part is that of a small rotation applied on the left, R_true = exp(d) R.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  // J^T W J at (or, after a last step, one step before) the pose, and sigma^2: what the covariance
  // is made of.
  Eigen::Matrix<double, 6, 6> normal_matrix = Eigen::Matrix<double, 6, 6>::Zero();
  double sigma2 = 0;
  int iterations = 0;
  bool converged = false;
  bool in_front = true;         // every point has z > 0 at the returned pose
};

// Throws InvalidInput for N < 4, size mismatch, non-finite input, loss_scale_px <= 0, or an
// initial pose that is not finite, not a rotation, or puts a point at or behind the camera.
RefinedPose refine_pose(const Eigen::Matrix3Xd& object, const Eigen::Matrix2Xd& image_px, const Camera& camera,
                        const Pose& initial, const RefineOptions& options = {});

namespace detail {
// Reasons for estimate_pose to stop refining a second branch before it converges.
struct EarlyStop {
  // When `after_iterations` iterations have run, stop if the cost is still above `cost_above`
  // (the branch cannot compete). Negative: off.
  int after_iterations = -1;
  double cost_above = 0;
  // Stop after an accepted step that puts the object plane's normal (marker frame `plane_normal`,
  // camera frame R * plane_normal) nearer `toward` than `away`: the run has crossed into the basin
  // of the pose whose normal is `toward` (`away` being that normal mirrored about the line of
  // sight). Zero plane_normal: off.
  Eigen::Vector3d plane_normal = Eigen::Vector3d::Zero();
  Eigen::Vector3d toward = Eigen::Vector3d::Zero(), away = Eigen::Vector3d::Zero();
  enum class Reason { none, not_competitive, crossed };
  Reason reason = Reason::none;  // out: why the run stopped early (converged is then false)
};
// On ideal pixels (distortion already removed, inputs already checked).
RefinedPose refine_pose_ideal(const Eigen::Matrix3Xd& object, const Eigen::Matrix2Xd& ideal_px, const Camera& camera,
                              const Pose& initial, const RefineOptions& options, EarlyStop* stop = nullptr);
// The covariance of a refined pose from its normal matrix (zero if that is not positive definite).
Eigen::Matrix<double, 6, 6> pose_covariance(const RefinedPose& refined);
// Residuals r_i = projection - x_i (2 x N) of a pose on ideal pixels.
Eigen::Matrix2Xd residuals(const Eigen::Matrix3Xd& object, const Eigen::Matrix2Xd& ideal_px, const Camera& camera,
                           const Pose& pose);
}  // namespace detail

}  // namespace semtwin::geometry
