// A rigid pose named by what it maps: camera_from_marker takes marker millimetres to camera
// millimetres, X_camera = R X_marker + t (OpenCV's camera frame: x right, y down, z forward).
#pragma once

#include <Eigen/Core>

namespace semtwin::geometry {

struct Pose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return R * x + t; }
  Pose inverse() const { return {R.transpose(), -(R.transpose() * t)}; }
  Pose operator*(const Pose& o) const { return {R * o.R, R * o.t + t}; }
};

// Angle of R_a^T R_b in degrees, robust near 0 and 180.
double rotation_angle_deg(const Eigen::Matrix3d& Ra, const Eigen::Matrix3d& Rb);

// The rotation nearest to M in the Frobenius norm (SVD projection, det +1).
Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& M);

// exp of a rotation vector (rad) and its inverse (angle in [0, pi]).
Eigen::Matrix3d rotation_from_vector(const Eigen::Vector3d& w);
Eigen::Vector3d vector_from_rotation(const Eigen::Matrix3d& R);

}  // namespace semtwin::geometry
