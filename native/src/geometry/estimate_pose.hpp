// The one pose entry the mapper calls: marker points and their images -> camera_from_marker.
//
//   1. input faults of the data (fewer than 4 points, NaN/inf, repeated points, collinear object
//      or image points) give a status, never a pose; malformed arguments (sizes, K) throw;
//   2. distortion is removed from the image points once;
//   3. coplanar object points: coplanar POSIT, both branches; others: classic POSIT;
//   4. Levenberg-Marquardt refinement of the better branch, and of the other one too when its
//      POSIT error is within `refine_alternative_ratio` of the better (otherwise it is returned
//      unrefined). Without a previous pose, the other branch stops early: if after two LM steps
//      it is not plausible beside the better (see ambiguity_chi2), it is returned as it is then; if a step
//      puts its plane normal nearer the better branch's normal than that normal's mirror about
//      the line of sight, it is on its way to the same optimum, which is then returned as the
//      alternative too (ambiguous); otherwise it is refined in full;
//   5. the branch with the smaller reprojection RMS is chosen, except that when both fit
//      (ambiguous: RMS within ambiguity_ratio and costs within ambiguity_chi2 noise variances)
//      and a previous pose is given the one nearer to it wins;
//   6. a final check: every point in front of the camera, the RMS below max_rms_px.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "geometry/camera.hpp"
#include "geometry/pose.hpp"
#include "geometry/posit.hpp"
#include "geometry/refine_pose.hpp"

namespace semtwin::geometry {

enum class PoseStatus {
  ok,
  too_few_points,    // fewer than 4 correspondences
  not_finite,        // NaN or infinite coordinates
  repeated_points,   // an object or image point occurs twice
  collinear_points,  // object or image points on one line (no unique pose)
  behind_camera,     // no pose puts every point in front of the camera
  not_converged,     // POSIT and refinement did not settle
  poor_fit,          // converged, but the reprojection RMS exceeds max_rms_px
};

const char* to_string(PoseStatus status);

struct EstimatePoseOptions {
  bool refine = true;
  RefineOptions refinement = fast_refinement();  // loss, iterations, tolerances
  PositOptions posit{100, 1e-2};     // refinement finishes the job: POSIT need not be tight
  // Two branches are both plausible (ambiguous) when their RMS are within ambiguity_ratio and
  // their costs (sums of squared errors, px^2) differ by at most ambiguity_chi2 times sigma^2 =
  // best cost / (2N - 6), the noise variance the better fit implies. Why 25: if the worse branch
  // were the truth at separation d sigma^2 from the other, the better fit's margin would be
  // about z^2 at most (cost difference -d + 2 sqrt(d) z, maximal over d at sqrt(d) = z) plus the
  // difference of the two fits' own chi^2(6) terms (sd ~5): beyond 25 is a 4-sigma event. With 36
  // points and sigma = 1 px the ratio 1.5 alone allows ~82 sigma^2; at 4-6 points it is the
  // ratio that binds.
  double ambiguity_ratio = 1.5;
  double ambiguity_chi2 = 25;
  // The other branch is refined too when its POSIT RMS is within this factor of the better one's
  // (within ambiguity_ratio when a previous pose is given, so that continuity can choose).
  double refine_alternative_ratio = 1.2;

  // Stops once the cost can fall by less than 1e-8 of itself: pose changes left are below 1e-3 of
  // the noise-induced uncertainty.
  static RefineOptions fast_refinement() {
    RefineOptions r;
    r.cost_tolerance = 1e-8;
    r.last_step_tolerance = 1e-7;
    r.covariance = false;  // estimate_pose computes it for the chosen branch only
    return r;
  }
  double max_rms_px = 5.0;           // above: status poor_fit (the pose is still returned)
  double planar_tolerance = 1e-4;    // out-of-plane / in-plane spread below which coplanar POSIT is used
};

struct PoseEstimate {
  PoseStatus status = PoseStatus::too_few_points;
  std::string message;               // what was wrong, for status != ok
  Pose pose;                         // camera_from_marker (meaningful for ok and poor_fit)
  double rms_px = 0;
  Eigen::VectorXd errors_px;         // reprojection error per point at `pose`
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();  // see RefinedPose
  bool has_alternative = false;      // coplanar: the other POSIT branch
  Pose alternative;
  double alternative_rms_px = 0;
  bool ambiguous = false;            // both branches plausible (ambiguity_ratio and ambiguity_chi2)
  bool coplanar = false;
  int posit_iterations = 0;
  int refine_iterations = 0;
};

// object: 3 x N marker mm; image: 2 x N measured pixels; K 3x3. Throws InvalidInput only for
// arguments that are malformed whatever the data (sizes differ, K or options invalid).
PoseEstimate estimate_pose(const Eigen::Matrix3Xd& object, const Eigen::Matrix2Xd& image_px, const Camera& camera,
                           const EstimatePoseOptions& options = {}, const std::optional<Pose>& previous = std::nullopt);

}  // namespace semtwin::geometry
