// Inverse kinematics: the values of chosen joints that bring a frame closest to a wanted pose,
// in the least-squares sense and within the joints' limits. Mapping uses it to turn the marker's
// measured pose into the five stage joints.
#pragma once

#include <string>
#include <vector>

#include "kinematics/kinematic_tree.hpp"

namespace semtwin {

struct InverseKinematicsOptions {
  // Weight of rotation against position: a rotation error of 1 rad costs as much as this many mm
  // of position error. About the marker's size, so that both are seen in the image alike.
  double length_scale_mm = 10.0;
  int max_iterations = 100;
  double tolerance_mm = 1e-9;  // stop when an update moves the frame less than this
  bool quantise = true;        // snap the result to the joints' steps
};

struct InverseKinematicsResult {
  Configuration q;               // full configuration: unsolved joints keep the seed's values
  double position_error_mm = 0;  // |target - reached| at the result
  double rotation_error_deg = 0;
  int iterations = 0;
  bool converged = false;
  std::vector<std::string> at_limit;  // joints that ended on a limit (the target lies beyond)
};

// Solves for `joints` (names of movable joints) so that chamber_from_frame(frame) approaches
// `chamber_from_target`. Damped Gauss-Newton with the joints kept inside their limits, started from
// the seed and, for full-turn joints, from the other quadrants too; the best solution wins.
InverseKinematicsResult solve_inverse_kinematics(const KinematicTree& tree, const std::string& frame,
                                                 const Eigen::Isometry3d& chamber_from_target,
                                                 const std::vector<std::string>& joints,
                                                 const Configuration& seed,
                                                 const InverseKinematicsOptions& options = {});

}  // namespace semtwin
