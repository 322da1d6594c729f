#include "geometry/point_checks.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

namespace semtwin::geometry {
namespace {

TEST(PointChecks, CountsRepeatedPoints) {
  Eigen::Matrix2Xd p(2, 5);
  p << 0, 1, 2, 1, 5,  //
      0, 1, 0, 1, 3;
  EXPECT_EQ(count_repeated(p), 1);
  p(1, 3) = 1.001;
  EXPECT_EQ(count_repeated(p), 0);
  Eigen::Matrix3Xd q = Eigen::Matrix3Xd::Random(3, 40);
  EXPECT_EQ(count_repeated(q), 0);
  q.col(17) = q.col(3);
  q.col(30) = q.col(3);
  EXPECT_EQ(count_repeated(q), 2);
}

TEST(PointChecks, Spread) {
  Eigen::Matrix3Xd p(3, 4);
  p.setZero();
  EXPECT_EQ(spread(p), Spread::point);
  p.row(0) << 0, 1, 2, 3;
  EXPECT_EQ(spread(p), Spread::line);
  p.row(1) << 0, 1, 0, 1;
  EXPECT_EQ(spread(p), Spread::plane);
  p.row(2) << 0, 0, 1, 0;
  EXPECT_EQ(spread(p), Spread::volume);
  Eigen::Matrix2Xd l(2, 3);
  l << 0, 1, 2, 0, 2, 4.000000001;
  EXPECT_EQ(spread(l), Spread::line);
  l(1, 2) = 5;
  EXPECT_EQ(spread(l), Spread::plane);
}

TEST(PointChecks, PrincipalAxesGiveThePlaneNormal) {
  Eigen::Matrix3Xd p = Eigen::Matrix3Xd::Random(3, 30);
  p.row(2).setZero();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Matrix3Xd q = R * p;
  Eigen::Vector3d sigma;
  const Eigen::Matrix3d axes = principal_axes(q, &sigma);
  EXPECT_NEAR(std::abs(axes.col(2).dot(R.col(2))), 1.0, 1e-12);
  EXPECT_LT(sigma(2), 1e-7);  // sqrt of an eigenvalue at rounding level
  EXPECT_NEAR(axes.determinant(), 1.0, 1e-12);
}

// The bound tests of collinear_coplanar must decide exactly as the eigenvalues do: random sets with
// spreads log-uniform from 1 down to 1e-8 in the second and third axis (many near the thresholds),
// in any orientation, position and scale, and a few tolerances, including ones below the bounds'
// range (always solved).
TEST(PointChecks, CollinearCoplanarDecidesAsThePrincipalSigmas) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  const double tolerances[][2] = {{1e-3, 1e-4}, {1e-3, 1e-3}, {1e-2, 1e-1}, {1e-6, 1e-7}, {0.5, 0.9}};
  int fast_decidable = 0;
  for (int k = 0; k < 20000; ++k) {
    const int n = 4 + int(u(rng) * 40);
    Eigen::Matrix3Xd p = Eigen::Matrix3Xd::Random(3, n);
    const double s1 = std::pow(10.0, -8 * u(rng)), s2 = s1 * std::pow(10.0, -8 * u(rng) * u(rng));
    p.row(1) *= s1;
    p.row(2) *= (k % 5 == 0) ? 0.0 : s2;
    const Eigen::Matrix3d R = Eigen::AngleAxisd(6 * u(rng), Eigen::Vector3d::Random().normalized()).toRotationMatrix();
    const double scale = std::pow(10.0, 6 * u(rng) - 3);
    p = ((scale * R * p).colwise() + scale * 10 * Eigen::Vector3d::Random()).eval();
    Eigen::Vector3d sigma;
    principal_sigmas(p, &sigma);
    for (const auto& tol : tolerances) {
      bool collinear = false, coplanar = false;
      collinear_coplanar(p, tol[0], tol[1], &collinear, &coplanar);
      ASSERT_EQ(collinear, !(sigma(1) >= tol[0] * sigma(0))) << k;
      ASSERT_EQ(coplanar, sigma(2) < tol[1] * sigma(0)) << k;
      if (sigma(1) > 2 * tol[0] * sigma(0)) ++fast_decidable;
    }
  }
  EXPECT_GT(fast_decidable, 20000);
}

}  // namespace
}  // namespace semtwin::geometry
