// Checks on point sets that every estimator here runs before trusting them: finiteness, repeated
// points and the dimension the points span (a point, a line, a plane or a volume). Tolerances are
// relative to the set's own extent, so they mean the same in pixels and in millimetres.
#pragma once

#include <Eigen/Core>

namespace semtwin::geometry {

enum class Spread { point, line, plane, volume };

// True when every coordinate is finite.
bool all_finite(const Eigen::MatrixXd& points);

// Number of points (columns) that repeat an earlier point to within rel_tol times the set's extent
// (the largest side of its bounding box), in every coordinate. O(N log N) for spread-out points.
int count_repeated(const Eigen::Matrix2Xd& points, double rel_tol = 1e-9);
int count_repeated(const Eigen::Matrix3Xd& points, double rel_tol = 1e-9);

// The dimension the points span: the singular values s1 >= s2 (>= s3) of the centred points decide,
// s_k / s1 < rel_tol counting as zero.
Spread spread(const Eigen::Matrix2Xd& points, double rel_tol = 1e-3);
Spread spread(const Eigen::Matrix3Xd& points, double rel_tol = 1e-3);

// The standard deviations s1 >= s2 >= s3 along the principal axes (closed-form 3x3 eigenvalues).
void principal_sigmas(const Eigen::Matrix3Xd& points, Eigen::Vector3d* sigma);

// The two decisions estimate_pose takes from principal_sigmas (s1 >= s2 >= s3), exactly as those
// values decide them: collinear = !(s2 >= line_tol s1), coplanar = s3 < plane_tol s1. Decided from
// the scatter matrix's invariants (trace, sum of principal 2x2 minors, determinant), which bound
// the eigenvalue ratios; the eigenvalues are solved for only when the bounds, with a factor 2 to
// spare and rounding allowed for, cannot decide (near a threshold, or for tolerances below 1e-5).
void collinear_coplanar(const Eigen::Matrix3Xd& points, double line_tol, double plane_tol, bool* collinear,
                        bool* coplanar);

// Principal axes of the centred points: columns sorted by decreasing standard deviation, which is
// returned in `sigma` (for 3-D points the last axis is the normal of the best-fitting plane).
Eigen::Matrix3d principal_axes(const Eigen::Matrix3Xd& points, Eigen::Vector3d* sigma = nullptr,
                               Eigen::Vector3d* centroid = nullptr);

}  // namespace semtwin::geometry
