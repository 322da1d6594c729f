// Where the closed-loop joints are, from the steps the drivers counted and the camera's
// measurements at rest: a Kalman filter whose state holds the joints and the mapping's depth
// bias b (mm along the camera's line of sight). A measurement is z = q + g b + v: g is the joints'
// change for 1 mm more depth of the marker, v the mapping's noise. Still frames average v, not b,
// which changes with the pose (tens of um within a millimetre of home; docs/control.md). With b
// in the state the steps carry the depth, to their travel error, and the camera the rest: the
// rotations' backlash, the drift across the line of sight. v is kept to its diagonal: the
// mapping's joint covariance couples y with the rotations, and weighing by it put y 0.1-0.3 mm
// off on the benchmark.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace semtwin::control {

class StepCameraEstimate {
 public:
  // q: the joints at the start, each known to within `variance`; wraps: the joints that are
  // angles modulo 360 degrees (their innovations are taken the short way round); the depth bias
  // starts at 0 with depth_bias_sigma_mm. InvalidInput on sizes or a sigma not positive.
  StepCameraEstimate(const Eigen::VectorXd& q, const Eigen::VectorXd& variance, std::vector<bool> wraps,
                     double depth_bias_sigma_mm);

  const Eigen::VectorXd& joints() const { return q_; }  // not wrapped: the caller keeps its range
  Eigen::VectorXd sigma() const;                        // each joint's 1 sigma
  double depth_bias_mm() const { return b_; }
  double depth_bias_sigma_mm() const;

  // A move: the joints change by `travel`, each with `variance` more (its drive's error).
  void carry(const Eigen::VectorXd& travel, const Eigen::VectorXd& variance);
  // A new set-point: the depth bias there differs from here by about its prior.
  void let_depth_bias_change();
  // A measurement at rest: z with its noise's variances (positive) and g (above).
  void fuse(const Eigen::VectorXd& z, const Eigen::VectorXd& noise_variance, const Eigen::VectorXd& depth_direction);
  // The estimate replaced by a measurement that says nothing of its precision: each joint's
  // 1 sigma given; the depth bias back to its prior.
  void restart(const Eigen::VectorXd& z, const Eigen::VectorXd& sigma);

 private:
  void check_size(const Eigen::VectorXd& v, const char* what) const;
  void check_measurement(const Eigen::VectorXd& z, const Eigen::VectorXd& noise_variance,
                         const Eigen::VectorXd& g) const;

  Eigen::VectorXd q_;
  double b_ = 0;
  Eigen::MatrixXd P_;  // of (q_, b_)
  std::vector<bool> wraps_;
  double bias_variance_;
};

}  // namespace semtwin::control
