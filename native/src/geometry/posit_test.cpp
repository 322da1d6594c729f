#include "geometry/posit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <utility>

#include "core/error.hpp"
#include "geometry/synthetic_scene.hpp"

namespace semtwin::geometry {
namespace {

using testing::make_pose;
using testing::marker_grid;
using testing::paper_camera;
using testing::project;

TEST(Posit, LambdaMuSatisfyTheConstraints) {
  // For I0, J0 in the plane normal to u, I = I0 + lambda u and J = J0 + mu u must be orthogonal and
  // of equal length (equations |I| = |J|, I . J = 0), for both solutions.
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d u = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    auto in_plane = [&]() {
      Eigen::Vector3d v(g(rng), g(rng), g(rng));
      return Eigen::Vector3d(v - v.dot(u) * u);
    };
    const Eigen::Vector3d I0 = in_plane(), J0 = in_plane();
    double l, m;
    detail::coplanar_lambda_mu(I0, J0, &l, &m);
    for (double sign : {1.0, -1.0}) {
      const Eigen::Vector3d I = I0 + sign * l * u, J = J0 + sign * m * u;
      const double scale = I0.squaredNorm() + J0.squaredNorm();
      EXPECT_NEAR(I.dot(J), 0.0, 1e-12 * scale);
      EXPECT_NEAR(I.squaredNorm(), J.squaredNorm(), 1e-12 * scale);
    }
    // Direct: lambda mu = -I0.J0 and lambda^2 - mu^2 = J0^2 - I0^2.
    EXPECT_NEAR(l * m, -I0.dot(J0), 1e-12 * (I0.squaredNorm() + J0.squaredNorm()));
    EXPECT_NEAR(l * l - m * m, J0.squaredNorm() - I0.squaredNorm(), 1e-12 * (I0.squaredNorm() + J0.squaredNorm()));
  }
  // The first solution is the principal square root of re + i im (re = J0^2 - I0^2, im = -2 I0.J0):
  // rho (cos, sin)(atan2(im, re) / 2), also on the axes and at 0.
  auto polar = [](const Eigen::Vector3d& I0, const Eigen::Vector3d& J0, double* l, double* m) {
    const double re = J0.squaredNorm() - I0.squaredNorm(), im = -2 * I0.dot(J0);
    const double rho = std::sqrt(std::sqrt(re * re + im * im)), theta = 0.5 * std::atan2(im, re);
    *l = rho * std::cos(theta), *m = rho * std::sin(theta);
  };
  const Eigen::Vector3d e0 = Eigen::Vector3d::UnitX(), e1 = Eigen::Vector3d::UnitY();
  const std::pair<Eigen::Vector3d, Eigen::Vector3d> cases[] = {
      {e0, 2 * e1}, {2 * e0, e1}, {e0, e1}, {e0, e0}, {e0, -e0}, {e0, 0 * e0}, {0 * e0, 0 * e0}, {e0, 1e-9 * e0 + e1},
      {3 * e0 + e1, -e0 + 0.5 * e1}, {-e0 + 0.5 * e1, 3 * e0 + e1}};
  for (const auto& [I0, J0] : cases) {
    double l, m, lp, mp;
    detail::coplanar_lambda_mu(I0, J0, &l, &m);
    polar(I0, J0, &lp, &mp);
    EXPECT_NEAR(l, lp, 1e-14) << I0.transpose() << " / " << J0.transpose();
    EXPECT_NEAR(m, mp, 1e-14) << I0.transpose() << " / " << J0.transpose();
  }
}

TEST(Posit, CoplanarRecoversExactPoseAndKeepsBothBranches) {
  const Camera cam = paper_camera();
  const Eigen::Matrix3Xd X = marker_grid();
  for (double tilt : {15.0, 30.0, 45.0}) {
    const Pose truth = make_pose(tilt, 20, 70, {3, -2, 100});
    const Eigen::Matrix2Xd x = project(cam, truth, X);
    const PositResult r = posit_coplanar(X, x, cam, {200, 1e-13});
    ASSERT_TRUE(r.branches[0].valid);
    EXPECT_TRUE(r.branches[0].converged);
    EXPECT_LT(rotation_angle_deg(r.best().pose.R, truth.R), 1e-7) << tilt;
    EXPECT_LT((r.best().pose.t - truth.t).norm(), 1e-7) << tilt;
    EXPECT_LT(r.best().error_px, 1e-6);
    // The second branch: a different, worse pose whose normal is near the mirror of the true one.
    ASSERT_TRUE(r.branches[1].valid) << tilt;
    EXPECT_GT(r.branches[1].error_px, r.branches[0].error_px);
    EXPECT_GT(rotation_angle_deg(r.branches[1].pose.R, truth.R), tilt * 0.5);
    EXPECT_TRUE(testing::flipped(truth, r.branches[1].pose));
  }
}

TEST(Posit, PicksTheRightBranchOverRandomViews) {
  // Noise-free views over the sweep's range of poses: the better branch is always the truth.
  const Camera cam = paper_camera();
  const Eigen::Matrix3Xd X = marker_grid();
  std::mt19937_64 rng(3);
  int right = 0;
  for (int k = 0; k < 100; ++k) {
    const Pose truth = testing::random_paper_pose(rng);
    const PositResult r = posit_coplanar(X, project(cam, truth, X), cam, {200, 1e-13});
    right += rotation_angle_deg(r.best().pose.R, truth.R) < 1e-6;
  }
  EXPECT_EQ(right, 100);
}

TEST(Posit, ClassicRecoversExactPoseOfAVolume) {
  const Camera cam = paper_camera();
  Eigen::Matrix3Xd X(3, 8);
  for (int i = 0; i < 8; ++i) X.col(i) << (i & 1 ? 5 : -5), (i & 2 ? 5 : -5), (i & 4 ? 6 : -4);
  const Pose truth = make_pose(35, 60, -20, {-4, 6, 120});
  const PositResult r = posit(X, project(cam, truth, X), cam, {200, 1e-13});
  ASSERT_TRUE(r.branches[0].valid);
  EXPECT_FALSE(r.branches[1].valid);
  EXPECT_TRUE(r.best().converged);
  EXPECT_LT(rotation_angle_deg(r.best().pose.R, truth.R), 1e-7);
  EXPECT_LT((r.best().pose.t - truth.t).norm(), 1e-7);
  EXPECT_NEAR(r.best().pose.R.determinant(), 1.0, 1e-12);
}

TEST(Posit, ScaledOrthographicIsTheFirstStepAndGoodWhenFar) {
  const Camera cam = paper_camera();
  const Eigen::Matrix3Xd X = marker_grid(6, 1.0);  // 1 mm marker
  const Pose truth = make_pose(30, 0, 10, {0, 0, 1000});
  const Eigen::Matrix2Xd x = project(cam, truth, X);
  const PositResult sop = pose_scaled_orthographic(X, x, cam);
  const PositResult once = posit_coplanar(X, x, cam, {1, 0});
  EXPECT_LT(rotation_angle_deg(sop.best().pose.R, once.best().pose.R), 1e-12);
  EXPECT_EQ(sop.best().iterations, 1);
  EXPECT_LT(rotation_angle_deg(sop.best().pose.R, truth.R), 0.2);  // SOP error ~ size / distance
  EXPECT_LT((sop.best().pose.t - truth.t).norm(), 1.0);
  // The same marker at 20 mm: SOP is worse than the full iteration.
  const Pose near = make_pose(30, 0, 10, {0, 0, 20});
  const Eigen::Matrix2Xd xn = project(cam, near, X);
  const double e_sop = rotation_angle_deg(pose_scaled_orthographic(X, xn, cam).best().pose.R, near.R);
  const double e_full = rotation_angle_deg(posit_coplanar(X, xn, cam, {200, 1e-13}).best().pose.R, near.R);
  EXPECT_LT(e_full, 1e-6);
  EXPECT_GT(e_sop, 100 * e_full);
}

TEST(Posit, WorksWithDistortionAndAnyPlane) {
  Camera cam = paper_camera();
  cam.distortion = {-0.3, 0.1, 0.001, -0.002, 0};
  // The marker plane is not z = 0 in its own frame: rotate and shift the grid.
  const Pose plane = make_pose(50, 30, 10, {1, 2, 3});
  Eigen::Matrix3Xd X = marker_grid();
  for (Eigen::Index i = 0; i < X.cols(); ++i) X.col(i) = plane * Eigen::Vector3d(X.col(i));
  const Pose truth = make_pose(20, 100, 200, {-5, 4, 95});
  const PositResult r = posit_coplanar(X, project(cam, truth, X), cam, {200, 1e-13});
  EXPECT_LT(rotation_angle_deg(r.best().pose.R, truth.R), 1e-6);
  EXPECT_LT((r.best().pose.t - truth.t).norm(), 1e-6);
}

TEST(Posit, DegenerateInputThrows) {
  const Camera cam = paper_camera();
  const Eigen::Matrix3Xd X = marker_grid();
  const Eigen::Matrix2Xd x = project(cam, make_pose(20, 0, 0, {0, 0, 100}), X);
  EXPECT_THROW(posit_coplanar(X.leftCols(3), x.leftCols(3), cam), InvalidInput);  // fewer than 4
  EXPECT_THROW(posit_coplanar(X, x.leftCols(30), cam), InvalidInput);             // sizes differ
  Eigen::Matrix2Xd nan = x;
  nan(0, 7) = NAN;
  EXPECT_THROW(posit_coplanar(X, nan, cam), InvalidInput);
  Eigen::Matrix3Xd rep = X;
  rep.col(9) = rep.col(2);
  EXPECT_THROW(posit_coplanar(rep, x, cam), InvalidInput);
  Eigen::Matrix2Xd rep_img = x;
  rep_img.col(9) = rep_img.col(2);
  EXPECT_THROW(posit_coplanar(X, rep_img, cam), InvalidInput);
  Eigen::Matrix3Xd line = X;
  line.row(1).setZero();
  line.row(0) = Eigen::RowVectorXd::LinSpaced(36, -5, 5);
  EXPECT_THROW(posit_coplanar(line, x, cam), InvalidInput);
  Eigen::Matrix3Xd volume = X;
  volume(2, 5) = 3;
  EXPECT_THROW(posit_coplanar(volume, x, cam), InvalidInput);
  EXPECT_THROW(posit(X, x, cam), InvalidInput);  // coplanar set to classic POSIT
}

TEST(Posit, PointsBehindTheCameraGiveNoValidBranch) {
  // A non-coplanar object straddling the camera: half of the points behind it. Whatever pose
  // POSIT tries cannot reproduce the views with every point in front, so no branch may claim
  // a small error with all points in front.
  const Camera cam = paper_camera();
  const testing::Views box = testing::box_straddling_the_camera(cam);
  const Eigen::Matrix3Xd& X = box.object;
  const Eigen::Matrix2Xd& x = box.image;
  const PositResult r = posit(X, x, cam);
  EXPECT_TRUE(!r.best().valid || r.best().error_px > 1.0);
}

}  // namespace
}  // namespace semtwin::geometry
