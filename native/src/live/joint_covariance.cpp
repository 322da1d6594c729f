#include "live/joint_covariance.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

namespace semtwin::live {

namespace {

// The linear map from the pose's perturbation (rotation vector in deg, translation in mm, as the
// pose refinement reports it) to the joints the inverse kinematics solves; nullopt when the
// joints do not determine the frame's pose.
std::optional<Eigen::MatrixXd> pose_to_joints(const KinematicTree& tree, const Configuration& q,
                                              const std::string& frame, const std::vector<int>& joints,
                                              double length_scale_mm) {
  constexpr double kRad = 3.14159265358979323846 / 180;
  const Eigen::Isometry3d camera_from_chamber = tree.chamber_from_camera(q).inverse();
  const Eigen::Vector3d t = (camera_from_chamber * tree.chamber_from_frame(frame, q)).translation();
  const Eigen::Matrix3d R = camera_from_chamber.linear();
  // The pose's perturbation (w deg, v mm) moves the frame's origin by w x t + v and turns it by w:
  // m = (rotation in rad, origin's displacement), what the inverse kinematics weighs.
  Eigen::Matrix<double, 6, 6> M = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix3d t_cross;
  t_cross << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  M.topLeftCorner<3, 3>() = kRad * Eigen::Matrix3d::Identity();
  M.bottomLeftCorner<3, 3>() = -kRad * t_cross;
  M.bottomRightCorner<3, 3>() = Eigen::Matrix3d::Identity();
  // A joint's motion moves the frame's origin by v and turns it by w (chamber, per joint unit).
  const Eigen::Matrix<double, 6, Eigen::Dynamic> chamber = tree.frame_jacobian(frame, q, joints);
  Eigen::MatrixXd J(6, joints.size());
  for (std::size_t k = 0; k < joints.size(); ++k) {
    J.col(k).head<3>() = R * chamber.col(k).tail<3>();
    J.col(k).tail<3>() = R * chamber.col(k).head<3>();
  }
  Eigen::Matrix<double, 6, 1> w;
  w << Eigen::Vector3d::Constant(length_scale_mm * length_scale_mm), Eigen::Vector3d::Ones();
  const Eigen::MatrixXd normal = J.transpose() * w.asDiagonal() * J;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(normal);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || ldlt.vectorD().minCoeff() <= 1e-12 * ldlt.vectorD().maxCoeff())
    return std::nullopt;
  return Eigen::MatrixXd(ldlt.solve(J.transpose() * w.asDiagonal()) * M);
}

}  // namespace

std::optional<Eigen::MatrixXd> joint_covariance(const KinematicTree& tree, const Configuration& q,
                                                const std::string& frame, const std::vector<int>& joints,
                                                const Eigen::Matrix<double, 6, 6>& pose_covariance,
                                                double length_scale_mm) {
  if (joints.empty() || !pose_covariance.allFinite() || pose_covariance.isZero(0)) return std::nullopt;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(pose_covariance);
  if (eig.eigenvalues().minCoeff() < -1e-12 * eig.eigenvalues().maxCoeff()) return std::nullopt;
  const auto A = pose_to_joints(tree, q, frame, joints, length_scale_mm);
  if (!A) return std::nullopt;
  Eigen::MatrixXd out = *A * pose_covariance * A->transpose();
  for (std::size_t k = 0; k < joints.size(); ++k) {
    const double step = tree.joint(joints[k]).step;
    out(k, k) += step * step / 12;
  }
  return Eigen::MatrixXd((out + out.transpose()) / 2);
}

std::optional<Eigen::VectorXd> joint_change(const KinematicTree& tree, const Configuration& q, const std::string& frame,
                                            const std::vector<int>& joints,
                                            const Eigen::Matrix<double, 6, 1>& pose_change, double length_scale_mm) {
  if (joints.empty() || !pose_change.allFinite()) return std::nullopt;
  const auto A = pose_to_joints(tree, q, frame, joints, length_scale_mm);
  if (!A) return std::nullopt;
  return Eigen::VectorXd(*A * pose_change);
}

}  // namespace semtwin::live
