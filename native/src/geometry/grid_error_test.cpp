#include "geometry/grid_error.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"

namespace semtwin::geometry {
namespace {

Eigen::Matrix3d translation(double tx, double ty) {
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
  T(0, 2) = tx, T(1, 2) = ty;
  return T;
}

TEST(GridError, ZeroForTheTrueHomography) {
  Eigen::Matrix3d Ht;
  Ht << 1.1, 0.05, 3, -0.02, 0.9, -7, 1e-4, 2e-5, 1;
  EXPECT_DOUBLE_EQ(grid_transfer_error(Ht, Ht, {640, 480}, {640, 480}, 10), 0.0);
  EXPECT_NEAR(symmetric_grid_error(Ht, Ht, {640, 480}, {640, 480}, 10), 0.0, 1e-9);
}

TEST(GridError, MeanOverTheGridPointsWhoseTrueImageIsInside) {
  // a 21 x 11 image at step 10: x in {0, 10, 20}, y in {0, 10}; inside a 15 x 15 image (true H the
  // identity) only x, y in {0, 10} remain. H doubles every coordinate: the error at p is |p|.
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  H(0, 0) = H(1, 1) = 2;
  const double expected = (0 + 10 + 10 + std::sqrt(200.0)) / 4;
  EXPECT_NEAR(grid_transfer_error(H, Eigen::Matrix3d::Identity(), {21, 11}, {15, 15}, 10), expected, 1e-12);
  // At step 20 only (0, 0) remains inside (x = 20 falls outside): the error is 0.
  EXPECT_NEAR(grid_transfer_error(H, Eigen::Matrix3d::Identity(), {21, 11}, {15, 15}, 20), 0.0, 1e-12);
}

TEST(GridError, SymmetricIsTheMeanOfBothWays) {
  // A shift of (3, 4) against the identity is 5 px off either way.
  EXPECT_NEAR(symmetric_grid_error(translation(3, 4), Eigen::Matrix3d::Identity(), {100, 80}, {100, 80}, 10), 5.0,
              1e-12);
  // The true H shifts by 50 px: from a 100 x 80 image into a 100 x 80 one, half of the columns map
  // inside each way; the estimate is 1 px off in x everywhere.
  EXPECT_NEAR(symmetric_grid_error(translation(51, 0), translation(50, 0), {100, 80}, {100, 80}, 10), 1.0, 1e-12);
}

TEST(GridError, NoValidFigure) {
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  // No grid point has its true image inside.
  EXPECT_TRUE(std::isnan(grid_transfer_error(I, translation(1000, 0), {100, 80}, {100, 80}, 10)));
  EXPECT_TRUE(std::isinf(symmetric_grid_error(I, translation(1000, 0), {100, 80}, {100, 80}, 10)));
  // A singular or non-finite estimate.
  Eigen::Matrix3d S = I;
  S(1, 1) = 0;
  EXPECT_TRUE(std::isinf(symmetric_grid_error(S, I, {100, 80}, {100, 80}, 10)));
  EXPECT_TRUE(std::isinf(symmetric_grid_error(Eigen::Matrix3d::Constant(NAN), I, {100, 80}, {100, 80}, 10)));
  EXPECT_THROW(grid_transfer_error(I, I, {100, 80}, {100, 80}, 0), InvalidInput);
}

}  // namespace
}  // namespace semtwin::geometry
