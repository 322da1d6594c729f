#include "geometry/estimate_pose.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "core/error.hpp"
#include "geometry/synthetic_scene.hpp"

namespace semtwin::geometry {
namespace {

using testing::make_pose;
using testing::marker_grid;
using testing::paper_camera;
using testing::project;

TEST(EstimatePose, ExactViewGivesExactPose) {
  const Camera cam = paper_camera();
  const Eigen::Matrix3Xd X = marker_grid();
  const Pose truth = make_pose(35, 120, 250, {4, -3, 98});
  const PoseEstimate e = estimate_pose(X, project(cam, truth, X), cam);
  ASSERT_EQ(e.status, PoseStatus::ok) << e.message;
  EXPECT_TRUE(e.coplanar);
  EXPECT_LT(rotation_angle_deg(e.pose.R, truth.R), 1e-8);
  EXPECT_LT((e.pose.t - truth.t).norm(), 1e-8);
  EXPECT_LT(e.errors_px.maxCoeff(), 1e-7);
  EXPECT_TRUE(e.has_alternative);
  EXPECT_GT(e.alternative_rms_px, 1.0);
  EXPECT_FALSE(e.ambiguous);
}

TEST(EstimatePose, NoisyViewsMatchTheRefinedOptimum) {
  // estimate_pose must land on the reprojection-error optimum: refining its answer again from the
  // truth gives the same pose.
  const Camera cam = paper_camera();
  const Eigen::Matrix3Xd X = marker_grid();
  std::mt19937_64 rng(21);
  for (int k = 0; k < 50; ++k) {
    const Pose truth = testing::random_paper_pose(rng);
    const Eigen::Matrix2Xd x = testing::add_noise(project(cam, truth, X), 0.5, rng);
    const PoseEstimate e = estimate_pose(X, x, cam);
    ASSERT_EQ(e.status, PoseStatus::ok) << e.message;
    const RefinedPose from_truth = refine_pose(X, x, cam, truth);
    if (testing::flipped(truth, e.pose)) continue;  // a genuinely ambiguous view
    // Same optimum to far below the noise (0.55 deg median error here; cost tolerance 1e-8).
    EXPECT_LT(rotation_angle_deg(e.pose.R, from_truth.pose.R), 5e-3);  // 1 % of the noise
    EXPECT_LE(e.rms_px, from_truth.rms_px * (1 + 1e-7));
    EXPECT_GT(e.covariance(0, 0), 0);
  }
}

TEST(EstimatePose, StoppingTheOtherBranchEarlyNeverLosesABetterFit) {
  // The second branch's refinement stops when a step takes it across to the first branch's side of
  // the planar ambiguity (it is then on its way to the first's optimum) or when, after two steps,
  // it is not within ambiguity_ratio. On flip-prone views (sigma = 1 px) refining it in full from
  // the same POSIT start must never end at a better fit than the one returned.
  const Camera cam = paper_camera();
  const Eigen::Matrix3Xd X = marker_grid();
  std::mt19937_64 rng(24);
  int crossed = 0, implausible = 0;
  for (int k = 0; k < 300; ++k) {
    const Pose truth = testing::random_paper_pose(rng);
    const Eigen::Matrix2Xd x = testing::add_noise(project(cam, truth, X), 1.0, rng);
    const PoseEstimate e = estimate_pose(X, x, cam);
    ASSERT_EQ(e.status, PoseStatus::ok) << e.message;
    const EstimatePoseOptions o;
    const PositResult pr = posit_coplanar(X, x, cam, o.posit);
    // Views whose other branch is not refined at all (POSIT RMS beyond refine_alternative_ratio)
    // are another rule's business (1 of these 300 views ends flipped by it).
    if (!pr.branches[1].valid || pr.branches[1].rms_px > o.refine_alternative_ratio * pr.branches[0].rms_px) continue;
    const RefinedPose other = refine_pose(X, x, cam, pr.branches[1].pose);
    EXPECT_GE(other.rms_px, e.rms_px * (1 - 1e-7)) << "view " << k;
    crossed += e.ambiguous && rotation_angle_deg(e.pose.R, e.alternative.R) == 0;
    // A distinct alternative within ambiguity_ratio is ambiguous exactly when its cost is within
    // ambiguity_chi2 noise variances (sigma^2 = best cost / (2N - 6)) of the best.
    const double n = double(X.cols()), cost = e.rms_px * e.rms_px * n;
    const double excess = (e.alternative_rms_px * e.alternative_rms_px * n - cost) / (cost / (2 * n - 6));
    if (e.alternative_rms_px <= o.ambiguity_ratio * e.rms_px && rotation_angle_deg(e.pose.R, e.alternative.R) > 1) {
      EXPECT_EQ(e.ambiguous, excess <= o.ambiguity_chi2 * (1 + 1e-9)) << "view " << k << ": excess " << excess;
      if (e.ambiguous) {
        // An ambiguous alternative is a refined optimum: refining it again to 1e-10 of the cost
        // moves it by far less than its own standard deviation (Mahalanobis distance of the
        // change in (rotation vector deg, t mm) under the covariance at the optimum; the
        // alternatives' flat valleys make that a better measure than degrees).
        const RefinedPose again = refine_pose(X, x, cam, e.alternative);
        Eigen::Matrix<double, 6, 1> d;
        d << vector_from_rotation(again.pose.R * e.alternative.R.transpose()) * (180 / M_PI),
            again.pose.t - e.alternative.t;
        EXPECT_LT(std::sqrt(d.dot(again.covariance.ldlt().solve(d))), 0.02) << "view " << k;
      }
      implausible += !e.ambiguous;
    }
  }
  EXPECT_GT(crossed, 10);  // the rule is exercised
  EXPECT_GT(implausible, 10);  // so is the cost criterion: these fit within 1.5 in RMS, not in cost
}

TEST(EstimatePose, DistortedImagesAndNonCoplanarObjects) {
  Camera cam = paper_camera();
  cam.distortion = {-0.25, 0.08, 5e-4, -1e-3, 0.0};
  Eigen::Matrix3Xd X(3, 10);
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> u(-5, 5);
  for (int i = 0; i < 10; ++i) X.col(i) << u(rng), u(rng), u(rng);
  const Pose truth = make_pose(30, 20, 40, {3, 3, 110});
  const PoseEstimate e = estimate_pose(X, project(cam, truth, X), cam);
  ASSERT_EQ(e.status, PoseStatus::ok) << e.message;
  EXPECT_FALSE(e.coplanar);
  EXPECT_FALSE(e.has_alternative);
  EXPECT_LT(rotation_angle_deg(e.pose.R, truth.R), 1e-7);
  EXPECT_LT((e.pose.t - truth.t).norm(), 1e-7);
}

TEST(EstimatePose, PreviousPoseChoosesBetweenAmbiguousBranches) {
  // A small, distant, slightly tilted marker with noisy corners: the two branches fit about as
  // well, and only continuity with the previous pose can tell them apart.
  Camera cam = paper_camera();
  const Eigen::Matrix3Xd X = marker_grid(4, 2.0);
  const Pose truth = make_pose(12, 30, 0, {0, 0, 300});
  std::mt19937_64 rng(23);
  const Eigen::Matrix2Xd x = testing::add_noise(project(cam, truth, X), 0.3, rng);
  const PoseEstimate free = estimate_pose(X, x, cam);
  ASSERT_EQ(free.status, PoseStatus::ok) << free.message;
  ASSERT_TRUE(free.ambiguous);
  ASSERT_TRUE(free.has_alternative);
  ASSERT_GT(rotation_angle_deg(free.pose.R, free.alternative.R), 1.0);  // two genuinely different poses
  const PoseEstimate toward_alt = estimate_pose(X, x, cam, {}, free.alternative);
  EXPECT_LT(rotation_angle_deg(toward_alt.pose.R, free.alternative.R), 1e-4);  // a flat valley: LM stops at 1e-8 of the cost
  EXPECT_LT(rotation_angle_deg(toward_alt.alternative.R, free.pose.R), 1e-4);
  const PoseEstimate toward_truth = estimate_pose(X, x, cam, {}, truth);
  EXPECT_FALSE(testing::flipped(truth, toward_truth.pose));
  // Without ambiguity the previous pose does not override a clearly better fit.
  const Pose clear = make_pose(40, 30, 0, {0, 0, 100});
  const Eigen::Matrix3Xd big = marker_grid();
  const Eigen::Matrix2Xd xc = project(cam, clear, big);
  const PoseEstimate first = estimate_pose(big, xc, cam);
  const PoseEstimate second = estimate_pose(big, xc, cam, {}, first.alternative);
  EXPECT_LT(rotation_angle_deg(second.pose.R, clear.R), 1e-8);
}

TEST(EstimatePose, DegenerateDataGivesAStatusNotAPose) {
  const Camera cam = paper_camera();
  const Eigen::Matrix3Xd X = marker_grid();
  const Eigen::Matrix2Xd x = project(cam, make_pose(20, 0, 0, {0, 0, 100}), X);
  EXPECT_EQ(estimate_pose(X.leftCols(3), x.leftCols(3), cam).status, PoseStatus::too_few_points);
  Eigen::Matrix2Xd nan = x;
  nan(0, 3) = NAN;
  EXPECT_EQ(estimate_pose(X, nan, cam).status, PoseStatus::not_finite);
  Eigen::Matrix3Xd inf = X;
  inf(2, 0) = INFINITY;
  EXPECT_EQ(estimate_pose(inf, x, cam).status, PoseStatus::not_finite);
  Eigen::Matrix3Xd rep = X;
  rep.col(5) = rep.col(6);
  EXPECT_EQ(estimate_pose(rep, x, cam).status, PoseStatus::repeated_points);
  Eigen::Matrix2Xd rep_img = x;
  rep_img.col(5) = rep_img.col(6);
  EXPECT_EQ(estimate_pose(X, rep_img, cam).status, PoseStatus::repeated_points);
  Eigen::Matrix3Xd line(3, 6);
  line << 0, 1, 2, 3, 4, 5, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0;
  EXPECT_EQ(estimate_pose(line, x.leftCols(6), cam).status, PoseStatus::collinear_points);
  // The marker seen edge-on: its image is a line.
  const Eigen::Matrix2Xd edge_on = project(cam, make_pose(90, 0, 0, {0, 0, 100}), X);
  const PoseEstimate e = estimate_pose(X, edge_on, cam);
  EXPECT_TRUE(e.status == PoseStatus::collinear_points || e.status == PoseStatus::repeated_points)
      << to_string(e.status);
}

TEST(EstimatePose, PointsBehindTheCameraAreReported) {
  // Half of a box behind the camera: no pose may be reported as ok.
  const Camera cam = paper_camera();
  const testing::Views box = testing::box_straddling_the_camera(cam);
  const Eigen::Matrix3Xd& X = box.object;
  const Eigen::Matrix2Xd& x = box.image;
  const PoseEstimate e = estimate_pose(X, x, cam);
  EXPECT_NE(e.status, PoseStatus::ok) << e.rms_px;
}

TEST(EstimatePose, WrongCorrespondencesAreAPoorFit) {
  const Camera cam = paper_camera();
  const Eigen::Matrix3Xd X = marker_grid();
  Eigen::Matrix2Xd x = project(cam, make_pose(20, 0, 0, {0, 0, 100}), X);
  std::mt19937_64 rng(24);
  for (int i = 35; i > 0; --i) x.col(i).swap(x.col(std::uniform_int_distribution<int>(0, i)(rng)));
  const PoseEstimate e = estimate_pose(X, x, cam);
  EXPECT_NE(e.status, PoseStatus::ok);
}

TEST(EstimatePose, MalformedArgumentsThrow) {
  const Camera cam = paper_camera();
  const Eigen::Matrix3Xd X = marker_grid();
  const Eigen::Matrix2Xd x = project(cam, make_pose(20, 0, 0, {0, 0, 100}), X);
  EXPECT_THROW(estimate_pose(X, x.leftCols(20), cam), InvalidInput);
  EstimatePoseOptions o;
  o.ambiguity_ratio = 0.5;
  EXPECT_THROW(estimate_pose(X, x, cam, o), InvalidInput);
  o = {};
  o.ambiguity_chi2 = 0;
  EXPECT_THROW(estimate_pose(X, x, cam, o), InvalidInput);
  Pose nan;
  nan.t.x() = NAN;
  EXPECT_THROW(estimate_pose(X, x, cam, {}, nan), InvalidInput);
}

}  // namespace
}  // namespace semtwin::geometry
