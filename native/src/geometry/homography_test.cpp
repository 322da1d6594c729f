#include "geometry/homography.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <random>

#include "core/error.hpp"

namespace semtwin::geometry {
namespace {

Eigen::Matrix3d sample_H() {
  Eigen::Matrix3d H;
  H << 0.9, 0.12, 30, -0.08, 1.1, -12, 2e-4, -1.5e-4, 1;
  return H;
}

Eigen::Matrix2Xd map(const Eigen::Matrix3d& H, const Eigen::Matrix2Xd& p) {
  Eigen::Matrix2Xd q(2, p.cols());
  for (Eigen::Index i = 0; i < p.cols(); ++i) q.col(i) = (H * p.col(i).homogeneous()).hnormalized();
  return q;
}

Eigen::Matrix2Xd random_points(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 640);
  Eigen::Matrix2Xd p(2, n);
  for (int i = 0; i < n; ++i) p.col(i) << u(rng), u(rng) * 0.75;
  return p;
}

TEST(Homography, HartleyNormalisationCentresAndScales) {
  const Eigen::Matrix2Xd p = random_points(50, 1);
  const Eigen::Matrix3d T = hartley_normalisation(p);
  Eigen::Matrix2Xd q(2, p.cols());
  for (Eigen::Index i = 0; i < p.cols(); ++i) q.col(i) = (T * p.col(i).homogeneous()).hnormalized();
  EXPECT_LT(q.rowwise().mean().norm(), 1e-12);
  EXPECT_NEAR(q.colwise().norm().mean(), std::sqrt(2.0), 1e-12);
  Eigen::Matrix2Xd same(2, 3);
  same.setConstant(4);
  EXPECT_THROW(hartley_normalisation(same), InvalidInput);
}

TEST(Homography, DesignMatrixRowsAreTheDltEquations) {
  const Eigen::Matrix3d H = sample_H();
  const Eigen::Matrix2Xd s = random_points(6, 2), d = map(H, s);
  const DesignMatrix A = dlt_design_matrix(s, d);
  ASSERT_EQ(A.rows(), 12);
  // Direct computation of the second row for point 0: (0 0 0 x y 1 -v x -v y -v).
  const double x = s(0, 0), y = s(1, 0), v = d(1, 0);
  Eigen::Matrix<double, 1, 9> row;
  row << 0, 0, 0, x, y, 1, -v * x, -v * y, -v;
  EXPECT_LT((A.row(1) - row).norm(), 1e-12);
  // The true h is in the null space.
  Eigen::Matrix<double, 9, 1> h;
  h << H(0, 0), H(0, 1), H(0, 2), H(1, 0), H(1, 1), H(1, 2), H(2, 0), H(2, 1), H(2, 2);
  EXPECT_LT((A * h).norm() / (A.norm() * h.norm()), 1e-12);
}

TEST(Homography, DltRecoversExactHomographyFromFourAndMany) {
  const Eigen::Matrix3d H = sample_H();
  for (int n : {4, 5, 60}) {
    const Eigen::Matrix2Xd s = random_points(n, 3 + n), d = map(H, s);
    const Eigen::Matrix3d E = homography_dlt(s, d);
    EXPECT_LT((E - H).norm() / H.norm(), 1e-9) << n;
    EXPECT_LT(transfer_errors(E, s, d).maxCoeff(), 1e-8) << n;
  }
}

TEST(Homography, DltIsLeastSquaresOnNoisyData) {
  // With noise, the DLT's transfer error is far below the noise-free error of a perturbed H.
  const Eigen::Matrix3d H = sample_H();
  Eigen::Matrix2Xd s = random_points(200, 9), d = map(H, s);
  std::mt19937_64 rng(4);
  std::normal_distribution<double> g(0, 0.5);
  for (Eigen::Index i = 0; i < d.size(); ++i) d.data()[i] += g(rng);
  const Eigen::Matrix3d E = homography_dlt(s, d);
  const Eigen::VectorXd e = transfer_errors(E, s, d);
  EXPECT_LT(std::sqrt(e.squaredNorm() / e.size()), 0.5 * std::sqrt(2.0) * 1.1);
  EXPECT_LT((map(E, s) - map(H, s)).colwise().norm().mean(), 0.2);
}

TEST(Homography, DegenerateInputThrows) {
  const Eigen::Matrix3d H = sample_H();
  const Eigen::Matrix2Xd s = random_points(6, 5), d = map(H, s);
  EXPECT_THROW(homography_dlt(s.leftCols(3), d.leftCols(3)), InvalidInput);  // fewer than 4
  EXPECT_THROW(homography_dlt(s, d.leftCols(5)), InvalidInput);              // sizes differ
  Eigen::Matrix2Xd nan = s;
  nan(1, 2) = NAN;
  EXPECT_THROW(homography_dlt(nan, d), InvalidInput);
  Eigen::Matrix2Xd rep = s;
  rep.col(4) = rep.col(1);
  EXPECT_THROW(homography_dlt(rep, map(H, rep)), InvalidInput);
  Eigen::Matrix2Xd line(2, 6);
  line << 0, 1, 2, 3, 4, 5, 0, 2, 4, 6, 8, 10;
  EXPECT_THROW(homography_dlt(line, map(H, line)), InvalidInput);
  // Four points, three of them collinear: the solution is not unique.
  Eigen::Matrix2Xd three(2, 4);
  three << 0, 10, 20, 5, 0, 10, 20, 30;
  EXPECT_THROW(homography_dlt(three, map(H, three)), InvalidInput);
}

TEST(Homography, ApplyMapsToInfinityAsNaN) {
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  H(2, 0) = 1;
  H(2, 2) = 0;
  EXPECT_TRUE(std::isnan(apply_homography(H, {0, 3}).x()));
  EXPECT_NEAR(apply_homography(H, {2, 3}).y(), 1.5, 1e-15);
}

}  // namespace
}  // namespace semtwin::geometry
