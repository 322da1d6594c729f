#include "live/joint_covariance.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "geometry/pose.hpp"
#include "kinematics/inverse_kinematics.hpp"

namespace semtwin::live {
namespace {

const std::string kReference = std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500.json";

// Draws poses from the covariance (left perturbations in the camera frame), solves the joints of
// each by the inverse kinematics, and compares their scatter with the prediction.
TEST(JointCovariance, PredictsTheScatterOfTheJointsSolvedFromNoisyPoses) {
  const semtwin::Setup setup = load_setup(kReference);
  const KinematicTree tree(setup);
  const Configuration q = tree.home();
  const std::vector<std::string> names = tree.joints_moving("marker");
  std::vector<int> joints;
  for (const auto& n : names) joints.push_back(tree.joint_index(n));
  Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();
  C.diagonal() << 0.2, 0.2, 0.1, 0.01, 0.01, 0.1;  // deg^2 and mm^2: depth the worst, as in a camera
  C(3, 5) = C(5, 3) = 0.005;
  const auto predicted = joint_covariance(tree, q, "marker", joints, C);
  ASSERT_TRUE(predicted);
  const Eigen::Isometry3d chamber_from_camera = tree.chamber_from_camera(q);
  const Eigen::Isometry3d camera_from_marker = chamber_from_camera.inverse() * tree.chamber_from_frame("marker", q);
  const Eigen::LLT<Eigen::Matrix<double, 6, 6>> L(C);
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0, 1);
  const int n = 400;
  Eigen::MatrixXd samples(names.size(), n);
  InverseKinematicsOptions o;
  o.quantise = false;  // the prediction's rounding term is then the only difference: tiny here
  for (int k = 0; k < n; ++k) {
    Eigen::Matrix<double, 6, 1> e;
    for (int i = 0; i < 6; ++i) e[i] = g(rng);
    const Eigen::Matrix<double, 6, 1> d = L.matrixL() * e;
    const Eigen::Vector3d w = d.head<3>() * (3.14159265358979323846 / 180);
    Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
    delta.linear() = Eigen::AngleAxisd(w.norm(), w.norm() > 0 ? w.normalized() : Eigen::Vector3d::UnitX()).toRotationMatrix();
    delta.translation() = d.tail<3>();
    const InverseKinematicsResult ik =
        solve_inverse_kinematics(tree, "marker", chamber_from_camera * delta * camera_from_marker, names, q, o);
    for (std::size_t j = 0; j < joints.size(); ++j) {
      double d = ik.q[joints[j]] - q[joints[j]];
      if (tree.joint(joints[j]).wraps) d = std::remainder(d, 360.0);  // 359.9 is -0.1
      samples(j, k) = d;
    }
  }
  const Eigen::MatrixXd centred = samples.colwise() - samples.rowwise().mean();
  const Eigen::MatrixXd observed = centred * centred.transpose() / (n - 1);
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const double ratio = std::sqrt(observed(j, j) / (*predicted)(j, j));
    EXPECT_GT(ratio, 0.85) << names[j];
    EXPECT_LT(ratio, 1.15) << names[j];
  }
}

TEST(JointCovariance, IsUnknownWithoutAPositiveCovariance) {
  const semtwin::Setup setup = load_setup(kReference);
  const KinematicTree tree(setup);
  std::vector<int> joints;
  for (const auto& n : tree.joints_moving("marker")) joints.push_back(tree.joint_index(n));
  EXPECT_FALSE(joint_covariance(tree, tree.home(), "marker", joints, Eigen::Matrix<double, 6, 6>::Zero()));
  EXPECT_FALSE(joint_covariance(tree, tree.home(), "marker", {}, Eigen::Matrix<double, 6, 6>::Identity()));
}

// The marker moved 0.1 mm deeper along the line of sight: the inverse kinematics of the moved
// pose changes the joints by what joint_change says (a linear map, so to first order).
TEST(JointChange, IsWhatTheInverseKinematicsOfTheMovedPoseGives) {
  const semtwin::Setup setup = load_setup(kReference);
  const KinematicTree tree(setup);
  const Configuration q = tree.home();
  std::vector<int> joints;
  for (const auto& n : tree.joints_moving("marker")) joints.push_back(tree.joint_index(n));
  const Eigen::Isometry3d chamber_from_camera = tree.chamber_from_camera(q);
  const Eigen::Isometry3d camera_from_marker = chamber_from_camera.inverse() * tree.chamber_from_frame("marker", q);
  Eigen::Matrix<double, 6, 1> deeper = Eigen::Matrix<double, 6, 1>::Zero();
  deeper.tail<3>() = 0.1 * camera_from_marker.translation().normalized();
  const auto dq = joint_change(tree, q, "marker", joints, deeper);
  ASSERT_TRUE(dq);
  Eigen::Isometry3d moved = camera_from_marker;
  moved.translation() += deeper.tail<3>();
  InverseKinematicsOptions o;
  o.quantise = false;
  const InverseKinematicsResult ik = solve_inverse_kinematics(tree, "marker", chamber_from_camera * moved, tree.joints_moving("marker"), q, o);
  for (std::size_t k = 0; k < joints.size(); ++k)
    EXPECT_NEAR(ik.q[joints[k]] - q[joints[k]], (*dq)[static_cast<Eigen::Index>(k)], 1e-4) << tree.joint_names()[joints[k]];
  EXPECT_GT(dq->norm(), 0.05);  // it moved the stage
  EXPECT_FALSE(joint_change(tree, q, "marker", {}, deeper));
}

}  // namespace
}  // namespace semtwin::live
