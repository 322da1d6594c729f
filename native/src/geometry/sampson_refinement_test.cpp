// The Sampson-error refinement: exact on exact data, its error in pixels whatever the frames'
// scales, and as good a fit as the forward-transfer one under Gaussian noise.
#include "geometry/sampson_refinement.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include <random>

#include "geometry/homography.hpp"
#include "geometry/robust_homography.hpp"

namespace semtwin::geometry {
namespace {

// A 2.5x zoom with rotation and a little perspective, as boat 1->5 of the Oxford set.
Eigen::Matrix3d zoom() {
  Eigen::Matrix3d H;
  H << 2.2, -1.1, 120, 1.1, 2.2, -300, 2e-4, -1e-4, 1;
  return H;
}

struct Pairs {
  Eigen::Matrix2Xd src, dst;
};

// Points over an 800 x 600 image, noise sigma in both.
Pairs noisy_pairs(const Eigen::Matrix3d& H, double sigma, int n, unsigned seed, double sigma_dst = -1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(0, 800), uy(0, 600);
  std::normal_distribution<double> noise(0, sigma), noise_dst(0, sigma_dst < 0 ? sigma : sigma_dst);
  Pairs p{Eigen::Matrix2Xd(2, n), Eigen::Matrix2Xd(2, n)};
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d x(ux(rng), uy(rng));
    const Eigen::Vector2d y = apply_homography(H, x);
    p.src.col(i) = x + Eigen::Vector2d(noise(rng), noise(rng));
    p.dst.col(i) = y + Eigen::Vector2d(noise_dst(rng), noise_dst(rng));
  }
  return p;
}

double grid_error(const Eigen::Matrix3d& H, const Eigen::Matrix3d& Ht) {
  double sum = 0;
  int n = 0;
  for (int y = 0; y <= 600; y += 20)
    for (int x = 0; x <= 800; x += 20, ++n)
      sum += (apply_homography(H, Eigen::Vector2d(x, y)) - apply_homography(Ht, Eigen::Vector2d(x, y))).norm();
  return sum / n;
}

TEST(SampsonRefinement, ExactDataStaysExact) {
  const Pairs p = noisy_pairs(zoom(), 0.0, 50, 1);
  EXPECT_LT(sampson_squared_errors(zoom(), p.src, p.dst).maxCoeff(), 1e-18);
  Eigen::Matrix3d H0 = zoom();
  H0(0, 2) += 2.0;  // 2 px off
  const Eigen::Matrix3d H = refine_homography_sampson(H0, p.src, p.dst);
  EXPECT_LT(grid_error(H, zoom()), 1e-6);
}

// Displacing only a destination point by d gives the Sampson error sqrt(d^T (I + A A^T)^-1 d), A
// the homography's Jacobian at the source point (to first order, the least displacement of both
// points that puts them back on H: part of it goes to the source point); in scaled frames, with
// the scales given, the same pixels.
TEST(SampsonRefinement, ErrorIsInPixelsOfBothImages) {
  Pairs p = noisy_pairs(zoom(), 0.0, 20, 2);
  p.dst.row(0).array() += 1.0;  // 1 px in x
  const Eigen::VectorXd e2 = sampson_squared_errors(zoom(), p.src, p.dst);
  for (int i = 0; i < 20; ++i) {
    Eigen::Matrix2d A;
    const double h = 1e-4;
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector2d step = Eigen::Vector2d::Unit(k) * h;
      A.col(k) = (apply_homography(zoom(), p.src.col(i) + step) - apply_homography(zoom(), p.src.col(i) - step)) / (2 * h);
    }
    const Eigen::Vector2d d(1.0, 0.0);
    const double expected = d.dot((Eigen::Matrix2d::Identity() + A * A.transpose()).inverse() * d);
    EXPECT_NEAR(e2(i), expected, 1e-3 * expected) << i;
  }
  const Eigen::Matrix3d Ts = hartley_normalisation(p.src), Td = hartley_normalisation(p.dst);
  const Eigen::Matrix2Xd ns = (Ts.topLeftCorner<2, 2>() * p.src).colwise() + Ts.topRightCorner<2, 1>();
  const Eigen::Matrix2Xd nd = (Td.topLeftCorner<2, 2>() * p.dst).colwise() + Td.topRightCorner<2, 1>();
  const Eigen::Matrix3d Hn = Td * zoom() * Ts.inverse();
  const Eigen::VectorXd e2n = sampson_squared_errors(Hn, ns, nd, Ts(0, 0), Td(0, 0));
  for (int i = 0; i < 20; ++i) EXPECT_NEAR(e2n(i), e2(i), 1e-9 * (1 + e2(i))) << i;
}

// A strong change of viewpoint (the local scale of H falls from about 1.3 to 0.4 across the image),
// noise of 0.7 px in both images, 20 draws. The Sampson fit is as close to the truth as the fit
// on the forward transfer error (measured: 0.175 / 0.174 px; with the noise in the source only,
// 0.092 / 0.094 px): under Gaussian noise the two fits are alike, and what find_homography gains
// from the Sampson error on real pairs comes from the matches it selects by it
// (docs/geometry.md). A broken step, scale or stopping rule shows here as a larger error.
Eigen::Matrix3d viewpoint() {
  Eigen::Matrix3d H;
  H << 0.9, 0.25, 40, -0.15, 1.1, 20, 1.6e-3, 1e-4, 1;
  return H;
}

TEST(SampsonRefinement, AsCloseToTheTruthAsTheForwardFitUnderGaussianNoise) {
  for (double sigma_dst : {0.7, 0.0}) {
    double sum_sampson = 0, sum_forward = 0;
    for (unsigned seed = 10; seed < 30; ++seed) {
      const Pairs p = noisy_pairs(viewpoint(), 0.7, 150, seed, sigma_dst);
      const Eigen::Matrix3d H0 = homography_dlt(p.src, p.dst);
      sum_sampson += grid_error(refine_homography_sampson(H0, p.src, p.dst), viewpoint());
      sum_forward += grid_error(refine_homography(H0, p.src, p.dst, 10), viewpoint());
    }
    std::printf("  noise 0.7 / %.1f px: mean grid error, Sampson fit %.3f px, forward fit %.3f px\n", sigma_dst,
                sum_sampson / 20, sum_forward / 20);
    EXPECT_LT(sum_sampson, 1.05 * sum_forward) << sigma_dst;
    EXPECT_LT(sum_sampson / 20, 0.2) << sigma_dst;
  }
}

TEST(SampsonRefinement, TooFewPointsReturnTheStart) {
  const Pairs p = noisy_pairs(zoom(), 0.5, 3, 3);
  const Eigen::Matrix3d H = refine_homography_sampson(zoom(), p.src, p.dst);
  EXPECT_TRUE(H.isApprox(zoom()));
}

}  // namespace
}  // namespace semtwin::geometry
