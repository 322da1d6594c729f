#include "geometry/point_checks.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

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

}  // namespace
}  // namespace semtwin::geometry
