#include "geometry/homography.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <string>

#include "core/error.hpp"
#include "geometry/point_checks.hpp"

namespace semtwin::geometry {

Eigen::Matrix3d hartley_normalisation(const Eigen::Matrix2Xd& p) {
  if (p.cols() == 0) throw InvalidInput("homography: no points");
  if (!p.allFinite()) throw InvalidInput("homography: points must be finite");
  const Eigen::Vector2d c = p.rowwise().mean();
  double mean_distance = 0;
  for (Eigen::Index i = 0; i < p.cols(); ++i) mean_distance += (p.col(i) - c).norm();
  mean_distance /= double(p.cols());
  if (!(mean_distance > 0)) throw InvalidInput("homography: all points coincide");
  const double s = std::sqrt(2.0) / mean_distance;
  Eigen::Matrix3d T;
  T << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
  return T;
}

DesignMatrix dlt_design_matrix(const Eigen::Matrix2Xd& src, const Eigen::Matrix2Xd& dst) {
  if (src.cols() != dst.cols()) throw InvalidInput("homography: src and dst must have the same number of points");
  DesignMatrix A(2 * src.cols(), 9);
  for (Eigen::Index i = 0; i < src.cols(); ++i) {
    const double x = src(0, i), y = src(1, i), u = dst(0, i), v = dst(1, i);
    A.row(2 * i) << x, y, 1, 0, 0, 0, -u * x, -u * y, -u;
    A.row(2 * i + 1) << 0, 0, 0, x, y, 1, -v * x, -v * y, -v;
  }
  return A;
}

Eigen::Matrix3d normalise_homography(const Eigen::Matrix3d& H) {
  const double f = H.norm();
  if (std::abs(H(2, 2)) > 1e-12 * f) return H / H(2, 2);
  return (H(2, 2) < 0 ? -1.0 : 1.0) * H / f;
}

Eigen::Matrix3d homography_dlt(const Eigen::Matrix2Xd& src, const Eigen::Matrix2Xd& dst) {
  if (src.cols() != dst.cols()) throw InvalidInput("homography: src and dst must have the same number of points");
  if (src.cols() < 4)
    throw InvalidInput("homography: needs at least 4 correspondences, got " + std::to_string(src.cols()));
  if (!src.allFinite() || !dst.allFinite()) throw InvalidInput("homography: points must be finite");
  if (count_repeated(src) > 0 || count_repeated(dst) > 0) throw InvalidInput("homography: repeated points");
  if (spread(src, 1e-9) != Spread::plane || spread(dst, 1e-9) != Spread::plane)
    throw InvalidInput("homography: points are collinear");
  const Eigen::Matrix3d Ts = hartley_normalisation(src), Td = hartley_normalisation(dst);
  const Eigen::Matrix2Xd ns = (Ts.topLeftCorner<2, 2>() * src).colwise() + Ts.topRightCorner<2, 1>();
  const Eigen::Matrix2Xd nd = (Td.topLeftCorner<2, 2>() * dst).colwise() + Td.topRightCorner<2, 1>();
  const DesignMatrix A = dlt_design_matrix(ns, nd);
  Eigen::JacobiSVD<DesignMatrix> svd(A, Eigen::ComputeFullV);
  const auto& s = svd.singularValues();  // 9 values for 2N >= 9, else 8
  // A unique solution needs rank 8: the eighth singular value must be clearly non-zero.
  if (!(s(7) > 1e-10 * s(0)))
    throw InvalidInput("homography: degenerate configuration (no unique homography, e.g. three of four points collinear)");
  const Eigen::Matrix<double, 9, 1> h = svd.matrixV().col(8);
  Eigen::Matrix3d Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  return normalise_homography(Td.inverse() * Hn * Ts);
}

Eigen::Vector2d apply_homography(const Eigen::Matrix3d& H, const Eigen::Vector2d& p) {
  const Eigen::Vector3d q = H * p.homogeneous();
  if (q.z() == 0) return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  return q.hnormalized();
}

Eigen::VectorXd transfer_errors(const Eigen::Matrix3d& H, const Eigen::Matrix2Xd& src, const Eigen::Matrix2Xd& dst) {
  if (src.cols() != dst.cols()) throw InvalidInput("homography: src and dst must have the same number of points");
  Eigen::VectorXd e(src.cols());
  for (Eigen::Index i = 0; i < src.cols(); ++i) e(i) = (apply_homography(H, src.col(i)) - dst.col(i)).norm();
  return e;
}

}  // namespace semtwin::geometry
