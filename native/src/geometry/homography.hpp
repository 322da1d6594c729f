// The plane-to-plane homography by the direct linear transform (DLT): dst_i ~ H src_i.
// Each correspondence gives two rows of A h = 0 (h the 9 entries of H row by row); both point sets
// are first moved to Hartley's normalised frame (centroid at 0, mean distance sqrt 2), and h is the
// right singular vector of A's smallest singular value. Pixel coordinates in and out.
#pragma once

#include <Eigen/Core>

namespace semtwin::geometry {

using DesignMatrix = Eigen::Matrix<double, Eigen::Dynamic, 9>;

// The similarity T with T [p;1] centred on the points' centroid at mean distance sqrt(2) from it.
// Throws InvalidInput when the points are not finite or all coincide.
Eigen::Matrix3d hartley_normalisation(const Eigen::Matrix2Xd& points);

// The 2N x 9 matrix A of the DLT equations for src -> dst as given (no normalisation):
//   [ x y 1  0 0 0  -u x  -u y  -u ]
//   [ 0 0 0  x y 1  -v x  -v y  -v ]   for src (x, y) and dst (u, v).
DesignMatrix dlt_design_matrix(const Eigen::Matrix2Xd& src, const Eigen::Matrix2Xd& dst);

// H by normalised DLT solved by SVD, scaled so that H(2,2) = 1 (or, if H(2,2) is ~0, to unit
// Frobenius norm with H(2,2) >= 0). Throws InvalidInput for fewer than 4 correspondences, sizes
// that differ, non-finite coordinates, repeated or collinear points, or any configuration whose
// solution is not unique (second-smallest singular value ~0).
Eigen::Matrix3d homography_dlt(const Eigen::Matrix2Xd& src, const Eigen::Matrix2Xd& dst);

// H applied to a point (dehomogenised). Returns NaN where the point maps to infinity.
Eigen::Vector2d apply_homography(const Eigen::Matrix3d& H, const Eigen::Vector2d& p);

// |H src_i - dst_i| in dst pixels, one per correspondence.
Eigen::VectorXd transfer_errors(const Eigen::Matrix3d& H, const Eigen::Matrix2Xd& src, const Eigen::Matrix2Xd& dst);

// Scale H so that H(2,2) = 1, or to unit Frobenius norm when |H(2,2)| is negligible.
Eigen::Matrix3d normalise_homography(const Eigen::Matrix3d& H);

}  // namespace semtwin::geometry
