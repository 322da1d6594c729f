// Which way the camera's bias goes in joint space, learnt from its disagreements with the steps.
//
// The mapping's error at rest is systematic (the twin's renders differ from the camera's frames,
// and that difference changes with the pose), and its direction is not the line of sight alone:
// a planar marker's depth is read together with its tilt. On the benchmark's still frames the
// camera's tilt was off by 0.9-1.1 deg and its rotation by 0.5-0.7 deg for every mm along the
// line of sight, while the mapping's covariance put the coupling at 0.17 deg/mm. So the
// direction is regressed on the data: each measurement's disagreement with the estimate, d = z - q
// (its depth l: d's translation projected on the line of sight's joint change g0), gives
//   g = (sum d l + lambda g0) / (sum l^2 + lambda),
// the joints' mean error per mm of depth error; lambda (mm^2) weighs g0, the pure line of
// sight, as the prior. Where the steps are as good as the camera, d is noise and g its
// regression: no worse than g0.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace semtwin::control {

class DepthBiasDirection {
 public:
  // prismatic: the joints whose units are mm (the depth is read off those); lambda_mm2 > 0.
  DepthBiasDirection(std::vector<bool> prismatic, double lambda_mm2);

  // A measurement's disagreement with the estimate (angles taken the short way round by the
  // caller) and the line of sight's joint change there. Ignored when g0 has no translation.
  void add(const Eigen::VectorXd& disagreement, const Eigen::VectorXd& line_of_sight);
  // The direction at a measurement whose line of sight's joint change is g0.
  Eigen::VectorXd direction(const Eigen::VectorXd& line_of_sight) const;
  int count() const { return count_; }
  // The mapping's noise covariance over the joints with its translations' ellipsoid turned so
  // that its long axis lies along g's translation (the smallest rotation that does it; the
  // lengths of its axes are kept). The mapping's long axis missed the errors' direction by about
  // 27 deg on the benchmark (its still frames' errors were 0.4-9 um across the learnt direction,
  // up to 200 um along it), so across the line of sight it claimed errors of tens of um the
  // camera did not make. Couplings of translations with other joints are dropped (the mapping's
  // covariance couples y with the rotations, and weighing by it once put y 0.1-0.3 mm off).
  Eigen::MatrixXd aimed_noise(const Eigen::MatrixXd& noise, const Eigen::VectorXd& g) const;

 private:
  std::vector<bool> prismatic_;
  double lambda_;
  Eigen::VectorXd sum_excess_;  // sum of (d l - l^2 g0) over the measurements: the learnt part
  double sum_l2_ = 0;
  int count_ = 0;
};

}  // namespace semtwin::control
