// How much of the mapping's reported noise across its line of sight the camera really makes,
// learnt from its disagreements with the estimate (covariance matching).
//
// The mapping's covariance comes from the photometric fit's residuals, which are mostly the
// twin's renders differing from the camera's frames, not noise: on the benchmark it reported
// 50-80 um on x, y and z at rest, while the still frames' errors were 0.4-9 um across the
// direction of its bias (up to 200 um along it, which the bias state takes). Weighed by the
// reported figure the camera could not correct what the steps got wrong across the line of
// sight. So across that direction, in the translations, the reported noise is scaled by
//   s = (sum |Q d|^2 - sum tr(Q P Q)) / sum tr(Q R Q),  clamped to [min_scale, 1],
// d the disagreement z - q before the measurement is taken, P the estimate's covariance and R
// the reported noise, Q the projection across the bias direction; s stays 1 until `warm_up`
// measurements have been seen. The camera is never taken as better than min_scale of what the
// mapping says, nor worse.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace semtwin::control {

class CameraNoiseScale {
 public:
  // prismatic: which joints are translations (mm); 0 < min_scale <= 1; warm_up >= 1.
  CameraNoiseScale(std::vector<bool> prismatic, double min_scale = 0.003, int warm_up = 3);

  // One measurement: its disagreement with the estimate, the reported noise R, the estimate's
  // joint covariance P, and the bias direction g (only its translations' direction is used).
  void observe(const Eigen::VectorXd& disagreement, const Eigen::MatrixXd& noise, const Eigen::MatrixXd& estimate,
               const Eigen::VectorXd& g);
  double scale() const;
  // R with its translations' part across g scaled by scale() (their couplings along g by its
  // square root).
  Eigen::MatrixXd scaled(const Eigen::MatrixXd& noise, const Eigen::VectorXd& g) const;

 private:
  Eigen::MatrixXd across(const Eigen::VectorXd& g) const;  // Q over all joints (0 on the rotations)

  std::vector<bool> prismatic_;
  double min_scale_;
  int warm_up_;
  double observed_ = 0, of_estimate_ = 0, of_noise_ = 0;
  int count_ = 0;
};

}  // namespace semtwin::control
