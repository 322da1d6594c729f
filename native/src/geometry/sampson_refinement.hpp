// Homography refinement on the Sampson error: the first-order approximation of the geometric
// (gold-standard) error, the least displacement of both points of a match, in pixels of their
// images, that puts them on the homography. Matches from a detector are noisy in both images; the
// forward transfer error puts all of a match's error in the destination image, magnified or shrunk
// by H's local scale, so a threshold on it means something different across the image (strong
// viewpoint change, zoom). find_homography selects its final inliers and fits them on this error.
#pragma once

#include <Eigen/Core>

namespace semtwin::geometry {

// Levenberg-Marquardt on sum_i r_i^T (J_i J_i^T)^-1 r_i from H0 (H(2,2) fixed to 1), with r_i the two
// DLT residuals of match i and J_i their derivatives by the match's four coordinates. The points
// may be in scaled frames: one pixel of the source image is `src_scale` units of src, one of the
// destination `dst_scale` units of dst, so that the noise of both is weighed in pixels. At most
// `iterations` steps; returns H0 when no step lowers the cost. Needs at least 4 matches.
Eigen::Matrix3d refine_homography_sampson(const Eigen::Matrix3d& H0, const Eigen::Matrix2Xd& src,
                                          const Eigen::Matrix2Xd& dst, double src_scale = 1.0,
                                          double dst_scale = 1.0, int iterations = 10);

// The squared Sampson error of each match under H, in pixels squared (frames as above); infinite
// where it is not defined (a match mapped to infinity).
Eigen::VectorXd sampson_squared_errors(const Eigen::Matrix3d& H, const Eigen::Matrix2Xd& src, const Eigen::Matrix2Xd& dst,
                               double src_scale = 1.0, double dst_scale = 1.0);

}  // namespace semtwin::geometry
