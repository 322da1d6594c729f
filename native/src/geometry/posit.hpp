// POSIT: pose from orthography and scaling with iterations.
//
// Notation (DeMenthon & Davis 1995; Oberkampf, DeMenthon & Davis 1996), in normalised image
// coordinates (focal length 1): reference point M0 (here the object point nearest the centroid),
// a_i = M_i - M0, (x_i, y_i) the image of M_i, Z0 the depth of M0, i, j, k the rows of R.
//   a_i . I = xi_i  = x_i (1 + eps_i) - x_0,   I = i / Z0          (s = 1 / Z0)
//   a_i . J = eta_i = y_i (1 + eps_i) - y_0,   J = j / Z0
//   eps_i = a_i . k / Z0                      (eps = 0: scaled orthographic projection, SOP)
// Classic POSIT (points spanning a volume): I = B xi, J = B eta with B = (A^T A)^-1 A^T.
// Coplanar POSIT: A has rank 2; B is its pseudo-inverse and u the unit normal of the object plane:
//   I = I0 + lambda u,  J = J0 + mu u,  I0 = B xi, J0 = B eta,
// and |I| = |J|, I . J = 0 give (lambda + i mu)^2 = (J0^2 - I0^2) - 2 i I0 . J0, i.e.
//   lambda = rho cos(theta), mu = rho sin(theta), rho^2 = |C|, 2 theta = arg C,
//   C = (J0^2 - I0^2) - 2 i (I0 . J0),  and the second solution (-lambda, -mu).
// The iterations run in a virtual camera rotated so that M0 lies on its optical axis (the image
// points are rotated with it, exactly): far off-axis markers otherwise make the scaled orthographic
// start so poor that the iteration can drift to the mirrored pose (docs/geometry.md).
// Both solutions start a branch. Each later iteration of a branch computes eps from the branch's
// pose, again gets two solutions and keeps the one with the smaller image error (paper, algorithm 1);
// a solution that puts any point behind the camera (1 + eps_i <= 0) is dropped, and so is a branch
// left without one. Branches stop when max_i |delta eps_i| < tolerance.
#pragma once

#include <Eigen/Core>

#include "geometry/camera.hpp"
#include "geometry/pose.hpp"

namespace semtwin::geometry {

// How a coplanar branch chooses between the two solutions of each later iteration:
//  by_error      the paper's rule: the one with the smaller image error;
//  by_continuity the one whose plane normal is nearer the branch's previous normal, so that each
//                branch stays on its own side of the planar ambiguity (see docs/geometry.md: near
//                frontal views the paper's rule can make both branches settle on a wrong pose).
enum class BranchChoice { by_error, by_continuity };

struct PositOptions {
  int max_iterations = 100;
  double tolerance = 1e-10;  // on max_i |delta eps_i| (eps is a relative depth)
  BranchChoice branch_choice = BranchChoice::by_continuity;
};

struct PositBranch {
  Pose pose;                 // camera_from_marker
  double error_px = 0;       // mean distance between image points and the pose's projections
  double rms_px = 0;         // root mean square of the same distances
  int iterations = 0;
  bool converged = false;
  bool valid = false;        // the branch exists and puts every point in front of the camera
};

// Up to two branches, the better (smaller error_px) first. branches[1].valid is false when the
// second branch put points behind the camera (or the set is not coplanar: classic POSIT has one).
struct PositResult {
  PositBranch branches[2];
  int count() const { return int(branches[0].valid) + int(branches[1].valid); }
  const PositBranch& best() const { return branches[0]; }
};

// Coplanar POSIT. object: 3xN marker mm (coplanar, any plane); image: 2xN pixels (ideal: any
// distortion in `camera` is removed first). Throws InvalidInput for N < 4, size mismatch,
// non-finite values, repeated points, collinear object or image points, or object points that are
// not coplanar (relative out-of-plane spread > 1e-4; use posit()).
PositResult posit_coplanar(const Eigen::Matrix3Xd& object, const Eigen::Matrix2Xd& image_px, const Camera& camera,
                           const PositOptions& options = {});

// Classic POSIT for object points that span a volume (throws InvalidInput if they are coplanar,
// and for the other input faults listed above). One branch.
PositResult posit(const Eigen::Matrix3Xd& object, const Eigen::Matrix2Xd& image_px, const Camera& camera,
                  const PositOptions& options = {});

// The scaled-orthographic pose (POS: the first POSIT step, eps = 0, no iteration): the variant for
// small, distant markers. Coplanar objects give two branches, others one.
PositResult pose_scaled_orthographic(const Eigen::Matrix3Xd& object, const Eigen::Matrix2Xd& image_px,
                                     const Camera& camera);

namespace detail {
// The cores on normalised coordinates (checked inputs); error_px weighs x by fx and y by fy.
PositResult posit_coplanar_normalised(const Eigen::Matrix3Xd& object, const Eigen::Matrix2Xd& normalised,
                                      double fx, double fy, const PositOptions& options);
PositResult posit_normalised(const Eigen::Matrix3Xd& object, const Eigen::Matrix2Xd& normalised, double fx,
                             double fy, const PositOptions& options);
// lambda, mu of the coplanar step (first solution; the second is the negation).
void coplanar_lambda_mu(const Eigen::Vector3d& I0, const Eigen::Vector3d& J0, double* lambda, double* mu);
}  // namespace detail

}  // namespace semtwin::geometry
