// How a reference rendered away from the stage pulls the mapped joints towards its own: the
// shading at the reference's pose (shadows, the bounce light, the specular lobe) is not the
// frame's, and the alignment meets the two part way. On the reference set-up a reference 1 deg
// off in tilt moves the mapped tilt 0.21 deg and the marker 50-100 um towards it, the same on the
// twin's renders and on captured frames; live, references come about a second late, 2-3 deg
// behind a knob turned at 2 deg/s.
//
// The pull is linear over a few degrees: measured m = t + A (r - t) for the stage at t and the
// reference at r, A's columns those of the rotation joints (a reference's translation moves the
// shading little). So t = m - A (I - A)^-1 (r - m).
//
//   ReferencePull pull(A);                       // from pull_column() per rotation joint
//   z = pull.corrected(measured, reference);     // both in the solved joints' order
#pragma once

#include <vector>

#include <Eigen/Core>

namespace semtwin::live {

class ReferencePull {
 public:
  ReferencePull() = default;  // unknown: corrected() returns the measurement
  // `pull` is n x n; `wraps` says which joints are full turns (their differences taken within
  // +-180). Throws InvalidInput for a non-square or non-finite matrix, or one whose I - A is
  // singular.
  ReferencePull(const Eigen::MatrixXd& pull, std::vector<bool> wraps);

  bool known() const { return pull_.size() > 0; }
  const Eigen::MatrixXd& matrix() const { return pull_; }
  // What the frame would have given against a reference at its own pose. The reference's offset is
  // taken as at most max_offset in each joint: beyond, the pull is no longer linear.
  Eigen::VectorXd corrected(const Eigen::VectorXd& measured, const Eigen::VectorXd& reference,
                            double max_offset = 5.0) const;

 private:
  Eigen::MatrixXd pull_, pull_times_inverse_;  // A and A (I - A)^-1
  std::vector<bool> wraps_;
};

// A's column for one joint from the joints one frame mapped to against references at the joint's
// value +delta and -delta (central difference; full-turn joints' differences within +-180).
Eigen::VectorXd pull_column(const Eigen::VectorXd& mapped_plus, const Eigen::VectorXd& mapped_minus, double delta,
                            const std::vector<bool>& wraps);

}  // namespace semtwin::live
