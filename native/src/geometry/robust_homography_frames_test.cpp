// find_homography with the matches' feature frames (match_frames.hpp): on synthetic scenes where
// the points alone prefer a wrong homography, and where they do not.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <random>

#include "core/error.hpp"
#include "geometry/homography.hpp"
#include "geometry/robust_homography.hpp"

namespace semtwin::geometry {
namespace {

struct Scene {
  Eigen::Matrix2Xd src, dst;
  MatchFrames frames;
  std::vector<bool> truth;  // on the true homography
  Eigen::Matrix3d H;        // the true homography
};

// H's Jacobian at x.
Eigen::Matrix2d jacobian(const Eigen::Matrix3d& H, const Eigen::Vector2d& x) {
  const Eigen::Vector3d p = H * x.homogeneous();
  const double u = p.x() / p.z(), v = p.y() / p.z();
  Eigen::Matrix2d J;
  J << H(0, 0) - u * H(2, 0), H(0, 1) - u * H(2, 1), H(1, 0) - v * H(2, 0), H(1, 1) - v * H(2, 1);
  return J / p.z();
}

// n matches in 640 x 480: a fraction `good` on the true H (0.7 px noise, frames as a detector
// would measure them: the orientation mapped as a gradient, J^-T, 5 degrees of noise, the scale
// ratio sqrt det J within 10 %), a fraction `decoys` within 0.7 px of a wrong homography (the
// true one turned 10 degrees and shifted 60 px) but with unrelated frames, the rest random.
Scene make_scene(int n, double good, double decoys, std::uint64_t seed) {
  Scene m;
  m.H << 1.05, 0.1, 20, -0.07, 0.95, 15, 1.2e-4, -2e-4, 1;
  Eigen::Matrix3d turn = Eigen::Matrix3d::Identity();
  const double a = 10 * M_PI / 180;
  turn << std::cos(a), -std::sin(a), 60, std::sin(a), std::cos(a), -30, 0, 0, 1;
  const Eigen::Matrix3d wrong = turn * m.H;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(0, 640), uy(0, 480), u01(0, 1), angle(0, 2 * M_PI), log_r(-1.5, 1.5);
  std::normal_distribution<double> noise(0, 0.7), turn_noise(0, 5 * M_PI / 180), scale_noise(0, 0.1);
  m.src.resize(2, n), m.dst.resize(2, n), m.truth.resize(n);
  m.frames = {Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::VectorXd(n)};
  for (int i = 0; i < n; ++i) {
    m.src.col(i) << ux(rng), uy(rng);
    const double kind = u01(rng);
    m.truth[i] = kind < good;
    m.frames.src_angle(i) = angle(rng);
    const Eigen::Vector2d jitter(noise(rng), noise(rng));
    if (m.truth[i]) {
      m.dst.col(i) = apply_homography(m.H, m.src.col(i)) + jitter;
      const Eigen::Matrix2d J = jacobian(m.H, m.src.col(i));
      const Eigen::Vector2d g = J.inverse().transpose() *
                                Eigen::Vector2d(std::cos(m.frames.src_angle(i)), std::sin(m.frames.src_angle(i)));
      m.frames.dst_angle(i) = std::atan2(g.y(), g.x()) + turn_noise(rng);
      m.frames.scale_ratio(i) = std::sqrt(J.determinant()) * std::exp(scale_noise(rng));
    } else {
      if (kind < good + decoys) m.dst.col(i) = apply_homography(wrong, m.src.col(i)) + jitter;
      else m.dst.col(i) << ux(rng), uy(rng);
      m.frames.dst_angle(i) = angle(rng);
      m.frames.scale_ratio(i) = std::exp(log_r(rng));
    }
  }
  return m;
}

// Mean distance between H and the true H over the true matches' source points (px).
double error_vs_truth(const Scene& m, const RobustHomography& r) {
  if (!r.found) return INFINITY;
  double sum = 0;
  int n = 0;
  for (Eigen::Index i = 0; i < m.src.cols(); ++i) {
    if (!m.truth[i]) continue;
    sum += (apply_homography(r.H, m.src.col(i)) - apply_homography(m.H, m.src.col(i))).norm();
    ++n;
  }
  return sum / n;
}

// 10 % of the matches on the true homography, 25 % near a wrong one: by points alone the wrong one
// wins (it has 2.5 times the inliers); its matches' frames disagree with it, the true ones' agree,
// and with the frames the true homography is found.
TEST(RobustHomographyFrames, FramesTellTheTrueHomographyFromADecoy) {
  int points_true = 0, frames_true = 0;
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    const Scene m = make_scene(400, 0.10, 0.25, 40 + seed);
    RobustHomographyOptions o;
    o.seed = seed + 1;
    const double e_points = error_vs_truth(m, find_homography(m.src, m.dst, o));
    const double e_frames = error_vs_truth(m, find_homography(m.src, m.dst, m.frames, o));
    std::printf("  seed %d: points %.3f px, frames %.3f px from the true H\n", int(seed), e_points, e_frames);
    points_true += e_points < 2;
    frames_true += e_frames < 2;
  }
  EXPECT_EQ(points_true, 0);
  EXPECT_EQ(frames_true, 5);
}

// Where the points find a good model at once (60 % on the true H), the frames are not used: the
// same result as without them, to the bit.
TEST(RobustHomographyFrames, EasyScenesGiveTheSameResultAsPointsAlone) {
  const Scene m = make_scene(300, 0.6, 0.05, 7);
  const RobustHomography a = find_homography(m.src, m.dst), b = find_homography(m.src, m.dst, m.frames);
  ASSERT_TRUE(a.found);
  EXPECT_EQ(a.H, b.H);
  EXPECT_EQ(a.inliers, b.inliers);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_LT(error_vs_truth(m, b), 0.5);
}

TEST(RobustHomographyFrames, DeterministicForASeed) {
  const Scene m = make_scene(300, 0.1, 0.2, 8);
  const RobustHomography a = find_homography(m.src, m.dst, m.frames), b = find_homography(m.src, m.dst, m.frames);
  EXPECT_EQ(a.H, b.H);
  EXPECT_EQ(a.inliers, b.inliers);
}

TEST(RobustHomographyFrames, BadFramesThrow) {
  const Scene m = make_scene(50, 0.5, 0.0, 9);
  MatchFrames short_frames = m.frames;
  short_frames.dst_angle.conservativeResize(49);
  EXPECT_THROW(find_homography(m.src, m.dst, short_frames), InvalidInput);
  MatchFrames zero_ratio = m.frames;
  zero_ratio.scale_ratio(3) = 0;
  EXPECT_THROW(find_homography(m.src, m.dst, zero_ratio), InvalidInput);
  MatchFrames nan_angle = m.frames;
  nan_angle.src_angle(2) = NAN;
  EXPECT_THROW(find_homography(m.src, m.dst, nan_angle), InvalidInput);
  RobustHomographyOptions o;
  o.frame_angle_tolerance_deg = 90;
  EXPECT_THROW(find_homography(m.src, m.dst, m.frames, o), InvalidInput);
  o = {};
  o.frame_scale_tolerance = 1;
  EXPECT_THROW(find_homography(m.src, m.dst, m.frames, o), InvalidInput);
  o = {};
  o.sample_scale_tolerance = 0.5;
  EXPECT_THROW(find_homography(m.src, m.dst, m.frames, o), InvalidInput);
  o = {};
  o.frame_lo_margin = -0.1;
  EXPECT_THROW(find_homography(m.src, m.dst, m.frames, o), InvalidInput);
}

}  // namespace
}  // namespace semtwin::geometry
