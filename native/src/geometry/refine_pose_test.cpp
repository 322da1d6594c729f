#include "geometry/refine_pose.hpp"

#include <gtest/gtest.h>

#include <random>

#include "core/error.hpp"
#include "geometry/synthetic_scene.hpp"

namespace semtwin::geometry {
namespace {

using testing::make_pose;
using testing::marker_grid;
using testing::paper_camera;
using testing::project;

Pose perturbed(const Pose& p, double deg, double mm) {
  Pose q = p;
  q.R = rotation_from_vector(Eigen::Vector3d(1, -2, 0.5).normalized() * deg * M_PI / 180) * p.R;
  q.t += Eigen::Vector3d(0.6, 0.3, -0.7).normalized() * mm;
  return q;
}

double cost(const Eigen::Matrix3Xd& X, const Eigen::Matrix2Xd& x, const Camera& c, const Pose& p) {
  return detail::residuals(X, x, c, p).squaredNorm();
}

TEST(RefinePose, ConvergesToTheExactPose) {
  const Camera cam = paper_camera();
  const Eigen::Matrix3Xd X = marker_grid();
  const Pose truth = make_pose(40, 10, 33, {2, 1, 100});
  const Eigen::Matrix2Xd x = project(cam, truth, X);
  const RefinedPose r = refine_pose(X, x, cam, perturbed(truth, 5, 3));
  EXPECT_TRUE(r.converged);
  EXPECT_LT(rotation_angle_deg(r.pose.R, truth.R), 1e-8);
  EXPECT_LT((r.pose.t - truth.t).norm(), 1e-8);
  EXPECT_LT(r.rms_px, 1e-8);
  EXPECT_EQ(r.errors_px.size(), 36);
}

TEST(RefinePose, ResidualsAreTheDirectProjection) {
  Camera cam = paper_camera();
  cam.skew = 1.5;
  const Eigen::Matrix3Xd X = marker_grid();
  const Pose p = make_pose(10, 0, 0, {0, 0, 100});
  const Eigen::Matrix2Xd x = Eigen::Matrix2Xd::Zero(2, 36);
  const Eigen::Matrix2Xd r = detail::residuals(X, x, cam, p);
  const Eigen::Vector3d q = p.R * X.col(7) + p.t;
  EXPECT_NEAR(r(0, 7), 1024 * q.x() / q.z() + 1.5 * q.y() / q.z() + 301.5, 1e-9);
  EXPECT_NEAR(r(1, 7), 1024 * q.y() / q.z() + 287.5, 1e-9);
}

TEST(RefinePose, ReachesAMinimumOnNoisyData) {
  const Camera cam = paper_camera();
  const Eigen::Matrix3Xd X = marker_grid();
  const Pose truth = make_pose(25, 70, -40, {-3, 2, 105});
  std::mt19937_64 rng(5);
  const Eigen::Matrix2Xd x = testing::add_noise(project(cam, truth, X), 1.0, rng);
  const RefinedPose r = refine_pose(X, x, cam, truth);
  const double c0 = cost(X, x, cam, r.pose);
  // No small perturbation of any of the six parameters lowers the cost.
  for (int k = 0; k < 6; ++k)
    for (double h : {-1e-6, 1e-6}) {
      Pose q = r.pose;
      if (k < 3) q.R = rotation_from_vector(Eigen::Vector3d::Unit(k) * h) * q.R;
      else q.t(k - 3) += h * 100;
      EXPECT_GE(cost(X, x, cam, q), c0 - 1e-9) << k;
    }
  EXPECT_NEAR(r.rms_px, std::sqrt(c0 / 36), 1e-12);
}

TEST(RefinePose, CovarianceMatchesMonteCarlo) {
  const Camera cam = paper_camera();
  const Eigen::Matrix3Xd X = marker_grid();
  const Pose truth = make_pose(30, 45, 10, {1, -1, 100});
  const Eigen::Matrix2Xd x0 = project(cam, truth, X);
  std::mt19937_64 rng(6);
  const int trials = 400;
  Eigen::Matrix<double, 6, Eigen::Dynamic> samples(6, trials);
  Eigen::Matrix<double, 6, 6> predicted = Eigen::Matrix<double, 6, 6>::Zero();
  for (int k = 0; k < trials; ++k) {
    const RefinedPose r = refine_pose(X, testing::add_noise(x0, 0.5, rng), cam, truth);
    samples.col(k).head<3>() = vector_from_rotation(r.pose.R * truth.R.transpose()) * 180 / M_PI;
    samples.col(k).tail<3>() = r.pose.t - truth.t;
    predicted += r.covariance / trials;
  }
  const Eigen::Matrix<double, 6, Eigen::Dynamic> c = samples.colwise() - samples.rowwise().mean();
  const Eigen::Matrix<double, 6, 6> empirical = c * c.transpose() / (trials - 1);
  for (int k = 0; k < 6; ++k) {
    EXPECT_GT(empirical(k, k), 0.75 * predicted(k, k)) << k;
    EXPECT_LT(empirical(k, k), 1.33 * predicted(k, k)) << k;
  }
  // The strong rotation / translation coupling of a small marker must be predicted too.
  const double corr_emp = empirical(1, 3) / std::sqrt(empirical(1, 1) * empirical(3, 3));
  const double corr_pred = predicted(1, 3) / std::sqrt(predicted(1, 1) * predicted(3, 3));
  EXPECT_NEAR(corr_emp, corr_pred, 0.1);
}

TEST(RefinePose, RobustLossResistsOutliers) {
  const Camera cam = paper_camera();
  const Eigen::Matrix3Xd X = marker_grid();
  const Pose truth = make_pose(20, 0, 0, {0, 0, 100});
  std::mt19937_64 rng(7);
  Eigen::Matrix2Xd x = testing::add_noise(project(cam, truth, X), 0.3, rng);
  for (int i : {3, 10, 17, 22, 30}) x.col(i) += Eigen::Vector2d(25, -30);  // five gross outliers
  RefineOptions plain, huber, cauchy;
  huber.loss = Loss::huber;
  cauchy.loss = Loss::cauchy;
  const double e_plain = rotation_angle_deg(refine_pose(X, x, cam, truth, plain).pose.R, truth.R);
  const double e_huber = rotation_angle_deg(refine_pose(X, x, cam, truth, huber).pose.R, truth.R);
  const double e_cauchy = rotation_angle_deg(refine_pose(X, x, cam, truth, cauchy).pose.R, truth.R);
  EXPECT_LT(e_huber, 0.5 * e_plain);
  EXPECT_LT(e_cauchy, 0.2 * e_plain);
}

TEST(RefinePose, BadInputThrows) {
  const Camera cam = paper_camera();
  const Eigen::Matrix3Xd X = marker_grid();
  const Pose truth = make_pose(20, 0, 0, {0, 0, 100});
  const Eigen::Matrix2Xd x = project(cam, truth, X);
  EXPECT_THROW(refine_pose(X.leftCols(3), x.leftCols(3), cam, truth), InvalidInput);
  EXPECT_THROW(refine_pose(X, x.leftCols(9), cam, truth), InvalidInput);
  Eigen::Matrix2Xd nan = x;
  nan(1, 1) = NAN;
  EXPECT_THROW(refine_pose(X, nan, cam, truth), InvalidInput);
  Pose behind = truth;
  behind.t.z() = -100;
  EXPECT_THROW(refine_pose(X, x, cam, behind), InvalidInput);
  Pose not_rotation = truth;
  not_rotation.R *= 1.1;
  EXPECT_THROW(refine_pose(X, x, cam, not_rotation), InvalidInput);
  RefineOptions o;
  o.loss_scale_px = 0;
  EXPECT_THROW(refine_pose(X, x, cam, truth, o), InvalidInput);
}

}  // namespace
}  // namespace semtwin::geometry
