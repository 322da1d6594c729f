// How sure the mapped joints are: the measured pose's covariance taken through the inverse
// kinematics that turned the pose into joints.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "kinematics/kinematic_tree.hpp"

namespace semtwin::live {

// The covariance of the joints `joints` (indices into q) that the inverse kinematics solves for
// `frame`, given the 6x6 covariance of camera_from_frame as the pose refinement reports it
// (rotation vector about the camera axes in degrees, then translation in mm, perturbed on the
// left: refine_pose.hpp). The inverse kinematics is a least squares over the frame's position
// and its rotation times `length_scale_mm` (inverse_kinematics.hpp), so the joints are A m with
// A = (J^T W J)^-1 J^T W; their covariance is A C_m A^T, plus each joint's rounding to its step
// (step^2 / 12). nullopt when the covariance is not positive semi-definite and non-zero, or
// the joints do not determine the frame's pose.
std::optional<Eigen::MatrixXd> joint_covariance(const KinematicTree& tree, const Configuration& q,
                                                const std::string& frame, const std::vector<int>& joints,
                                                const Eigen::Matrix<double, 6, 6>& pose_covariance,
                                                double length_scale_mm = 10.0);

// The joints' change for a small change of that pose (same units and frame), through the same
// inverse kinematics: e.g. the marker 1 mm deeper along the line of sight. nullopt when the joints
// do not determine the frame's pose.
std::optional<Eigen::VectorXd> joint_change(const KinematicTree& tree, const Configuration& q, const std::string& frame,
                                            const std::vector<int>& joints,
                                            const Eigen::Matrix<double, 6, 1>& pose_change,
                                            double length_scale_mm = 10.0);

}  // namespace semtwin::live
