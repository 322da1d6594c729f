#include "geometry/match_frames.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <vector>

namespace semtwin::geometry {
namespace {

constexpr double kDeg = M_PI / 180;

// One match at (x, y) with the given frames, tested under H with 20 degrees and a factor 2.
bool agrees(const Eigen::Matrix3d& H, double x, double y, double ratio, double src_deg, double dst_deg) {
  MatchFrames f{Eigen::VectorXd::Constant(1, ratio), Eigen::VectorXd::Constant(1, src_deg * kDeg),
                Eigen::VectorXd::Constant(1, dst_deg * kDeg)};
  const FrameColumns c = frame_columns(f, 1.0, 1.0, 20, 2.0);
  return frame_agrees(H, H.determinant(), x, y, c, 0);
}

// A similarity (scale 2, turned 30 degrees): the frames must turn by 30 and scale by 2.
TEST(MatchFrames, SimilarityTurnsAndScalesTheFrame) {
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  H.topLeftCorner<2, 2>() << 2 * std::cos(30 * kDeg), -2 * std::sin(30 * kDeg), 2 * std::sin(30 * kDeg),
      2 * std::cos(30 * kDeg);
  H(0, 2) = 15, H(1, 2) = -4;
  EXPECT_TRUE(agrees(H, 100, 50, 2.0, 10, 40));
  EXPECT_TRUE(agrees(H, 100, 50, 2.6, 10, 55));   // within 20 degrees and a factor 2
  EXPECT_FALSE(agrees(H, 100, 50, 2.0, 10, 65));  // turned 55: 25 off
  EXPECT_FALSE(agrees(H, 100, 50, 2.0, 10, 220)); // the opposite direction
  EXPECT_FALSE(agrees(H, 100, 50, 4.5, 10, 40));  // scaled 4.5 against 2
  EXPECT_FALSE(agrees(H, 100, 50, 0.9, 10, 40));
}

// An anisotropic map: orientations come from image gradients, which map by J^-T, not by J.
// J = diag(2, 0.5): a gradient at 45 degrees goes to (0.5, 2), at 76 degrees; J would send the
// direction to (2, 0.5), at 14 degrees.
TEST(MatchFrames, OrientationsMapAsGradients) {
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  H(0, 0) = 2, H(1, 1) = 0.5;
  const double covector = std::atan2(2.0, 0.5) / kDeg, vector = std::atan2(0.5, 2.0) / kDeg;
  EXPECT_TRUE(agrees(H, 10, 10, 1.0, 45, covector));
  EXPECT_FALSE(agrees(H, 10, 10, 1.0, 45, vector));
}

// Under a perspective map the local scale is sqrt det J = sqrt(det H / w^3): it changes across
// the image, and the test follows it.
TEST(MatchFrames, ScaleFollowsTheLocalJacobian) {
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  H(2, 0) = 1e-3;  // w = 1 + x / 1000
  const double w = 1 + 600e-3, local = std::sqrt(1 / (w * w * w));  // at x = 600: 0.49
  EXPECT_TRUE(agrees(H, 600, 0, local, 0, 0));
  EXPECT_FALSE(agrees(H, 600, 0, 2.5 * local, 0, 0));  // 2.5x the local scale
  EXPECT_TRUE(agrees(H, 0, 0, 1.0, 0, 0));
  EXPECT_FALSE(agrees(H, -1500, 0, 1.0, 0, 0));  // behind the camera (w < 0)
}

// Frames in normalised coordinates: a dst frame scaled by kd per pixel and a src frame by ks
// change the ratio by kd / ks, which frame_columns applies.
TEST(MatchFrames, NormalisedFramesScaleTheRatio) {
  MatchFrames f{Eigen::VectorXd::Constant(1, 3.0), Eigen::VectorXd::Zero(1), Eigen::VectorXd::Zero(1)};
  const FrameColumns c = frame_columns(f, 0.01, 0.02, 20, 2.0);
  EXPECT_NEAR(c.r2[0], 36.0, 1e-12);  // (3 * 0.02 / 0.01)^2
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  H(0, 0) = H(1, 1) = 6;  // 3 px per px is 6 units per unit here
  EXPECT_TRUE(frame_agrees(H, H.determinant(), 0.1, 0.1, c, 0));
}

TEST(MatchFrames, SimilaritiesOfTwoMatches) {
  MatchFrames f{Eigen::Vector3d(1.0, 1.4, 3.0), Eigen::Vector3d(0, 100 * kDeg, 0),
                Eigen::Vector3d(30 * kDeg, 160 * kDeg, 30 * kDeg)};
  const MatchSimilarities m = match_similarities(frame_columns(f, 1, 1, 20, 2), 40, 2.0);
  EXPECT_TRUE(m.agree(0, 1));   // turned 30 and 60 (30 apart), scaled 1 and 1.4
  EXPECT_FALSE(m.agree(0, 2));  // scaled 1 and 3
  EXPECT_FALSE(m.agree(1, 2));
  EXPECT_TRUE(m.agree(2, 2));
}

// The window of matches turned by about the same angle, across the wrap at +-180 degrees.
TEST(MatchFrames, TurnWindowWrapsAround) {
  const double turns[] = {-175, -100, 0, 10, 45, 170};  // dst - src, degrees
  const int n = 6;
  MatchFrames f{Eigen::VectorXd::Ones(n), Eigen::VectorXd::Zero(n), Eigen::VectorXd(n)};
  for (int i = 0; i < n; ++i) f.dst_angle(i) = turns[i] * kDeg;
  const MatchSimilarities m = match_similarities(frame_columns(f, 1, 1, 20, 2), 40, 2.0);
  auto window = [&](int i) {
    int first = 0, count = 0;
    m.turn_window(i, &first, &count);
    std::vector<int> out;
    for (int k = 0; k < count; ++k) out.push_back(m.by_turn[(first + k) % n]);
    std::sort(out.begin(), out.end());
    return out;
  };
  EXPECT_EQ(window(0), (std::vector<int>{0, 5}));  // -175 and 170 are 15 apart
  EXPECT_EQ(window(5), (std::vector<int>{0, 5}));
  EXPECT_EQ(window(2), (std::vector<int>{2, 3}));
  EXPECT_EQ(window(4), (std::vector<int>{3, 4}));
  EXPECT_EQ(window(1), (std::vector<int>{1}));
}

}  // namespace
}  // namespace semtwin::geometry
