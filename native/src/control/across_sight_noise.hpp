// How precise the camera really is across its line of sight, learnt from its disagreements with
// the estimate, in place of what the mapping's covariance claims there.
//
// The mapping's covariance of a still average comes from its residuals, which at rest are the
// twin's renders against the camera's frames: a systematic difference that moves the marker along
// the line of sight (the depth bias the estimate models) but hardly across it. On the control
// benchmark it claimed 41-61 um across the line of sight, once the rotations are known 5-41 um,
// while the still frames erred by 2-3 um there. Weighed by that claim the camera could not teach
// the drives' backlash (5 um) or pitch, and the closed loop did little better than counting steps.
//
// Each measurement's disagreement d = z - q with the estimate, its translations taken across the
// learnt depth direction g (Q = I - g g^T over the translations), gives a ratio
//   |Q d|^2 / trace(Q C Q)
// of what was seen to what the mapping's covariance C claimed there. The ratios are averaged with
// forgetting (the estimate's own error is in d: it shrinks as the drives are learnt), starting
// from a prior of ratio 1 (the claim) that is forgotten as they are, each capped at 1 (a single wild measurement must not make the camera
// count for less than the mapping says), and the covariance's across part is scaled by the mean.
// Conservative by construction: d includes the estimate's error, so the scale is an upper bound.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace semtwin::control {

class AcrossSightNoise {
 public:
  // prismatic: the joints in mm (the translations, where the line of sight lies); floor_mm >= 0:
  // a 1 sigma (mm) added across the line of sight whatever was learnt (the camera's error there
  // that its disagreements with the estimate do not show: the estimate, taught by the camera,
  // shares part of it); prior_weight: how many measurements the claim counts for; forgetting in
  // (0, 1]: each older measurement's weight is multiplied by it; floor in (0, 1]: the smallest
  // variance ratio ever applied. InvalidInput on values out of range.
  explicit AcrossSightNoise(std::vector<bool> prismatic, double floor_mm = 0, double prior_weight = 2.0,
                            double forgetting = 0.9, double floor = 1e-3);

  // A measurement's disagreement with the estimate (angles the short way round), the covariance
  // the mapping gave it and the depth direction g. Ignored when g has no translation.
  void add(const Eigen::VectorXd& disagreement, const Eigen::MatrixXd& claimed, const Eigen::VectorXd& g);
  // The variance ratio applied across the line of sight: 1 until measurements say otherwise.
  double scale() const;
  int count() const { return count_; }
  // `claimed` with its translations' part across g scaled by scale() (D C D^T, D = g g^T + sqrt(s) Q
  // on the translations, the identity elsewhere: still a covariance), plus floor_mm^2 Q.
  Eigen::MatrixXd scaled(const Eigen::MatrixXd& claimed, const Eigen::VectorXd& g) const;

 private:
  // Q over all joints (zero outside the translations); false when g has no translation.
  bool across(const Eigen::VectorXd& g, Eigen::MatrixXd* Q) const;
  void check(const Eigen::MatrixXd& c, const Eigen::VectorXd& g) const;

  std::vector<bool> prismatic_;
  double forgetting_, floor_, floor_mm_;
  double sum_ratio_, sum_weight_;  // the prior (ratio 1) and the ratios, older ones forgotten
  int count_ = 0;
};

}  // namespace semtwin::control
