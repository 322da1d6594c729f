#include "geometry/camera.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"

namespace semtwin::geometry {
namespace {

TEST(Camera, FromMatrixRejectsBadK) {
  Eigen::Matrix3d K;
  K << 1000, 0, 320, 0, 1000, 240, 0, 0, 1;
  EXPECT_NO_THROW(Camera::from_matrix(K));
  Eigen::Matrix3d bad = K;
  bad(0, 0) = -1;
  EXPECT_THROW(Camera::from_matrix(bad), InvalidInput);
  bad = K;
  bad(2, 2) = 2;
  EXPECT_THROW(Camera::from_matrix(bad), InvalidInput);
  bad = K;
  bad(1, 0) = 0.5;
  EXPECT_THROW(Camera::from_matrix(bad), InvalidInput);
  bad = K;
  bad(0, 2) = NAN;
  EXPECT_THROW(Camera::from_matrix(bad), InvalidInput);
  Distortion d;
  d.k1 = INFINITY;
  EXPECT_THROW(Camera::from_matrix(K, d), InvalidInput);
}

TEST(Camera, PixelAndNormalisedAreInverse) {
  Eigen::Matrix3d K;
  K << 900, 2, 301.5, 0, 950, 287.5, 0, 0, 1;
  const Camera c = Camera::from_matrix(K);
  EXPECT_TRUE(c.matrix().isApprox(K));
  const Eigen::Vector2d p(17.25, 400.5);
  EXPECT_LT((c.pixel(c.normalised(p)) - p).norm(), 1e-12);
  // The principal point is the image of the optical axis.
  EXPECT_LT(c.normalised({301.5, 287.5}).norm(), 1e-15);
  // Direct computation: u = fx x + s y + cx.
  EXPECT_NEAR(c.pixel({0.1, 0.2}).x(), 900 * 0.1 + 2 * 0.2 + 301.5, 1e-12);
}

TEST(Camera, UndistortInvertsDistort) {
  Camera c;
  c.fx = c.fy = 600;
  c.cx = 320, c.cy = 240;
  c.distortion = {-0.2, 0.05, 1e-3, -5e-4, 0.01};
  for (double x : {-0.4, -0.1, 0.0, 0.25})
    for (double y : {-0.3, 0.05, 0.3}) {
      const Eigen::Vector2d n(x, y);
      const Eigen::Vector2d m = c.distort(n);
      EXPECT_LT((c.undistort(m) - n).norm(), 1e-10);
    }
  // Direct evaluation of the radial term on the x axis: x (1 + k1 r^2 + k2 r^4 + k3 r^6) + p2 (3 x^2).
  const double x = 0.3, r2 = x * x;
  EXPECT_NEAR(c.distort({x, 0}).x(), x * (1 - 0.2 * r2 + 0.05 * r2 * r2 + 0.01 * r2 * r2 * r2) - 5e-4 * 3 * r2, 1e-15);
}

}  // namespace
}  // namespace semtwin::geometry
