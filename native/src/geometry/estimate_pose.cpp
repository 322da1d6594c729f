#include "geometry/estimate_pose.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "core/error.hpp"
#include "geometry/point_checks.hpp"

namespace semtwin::geometry {

const char* to_string(PoseStatus s) {
  switch (s) {
    case PoseStatus::ok: return "ok";
    case PoseStatus::too_few_points: return "too_few_points";
    case PoseStatus::not_finite: return "not_finite";
    case PoseStatus::repeated_points: return "repeated_points";
    case PoseStatus::collinear_points: return "collinear_points";
    case PoseStatus::behind_camera: return "behind_camera";
    case PoseStatus::not_converged: return "not_converged";
    case PoseStatus::poor_fit: return "poor_fit";
  }
  return "unknown";
}

namespace {

PoseEstimate fail(PoseStatus s, std::string message) {
  PoseEstimate e;
  e.status = s;
  e.message = std::move(message);
  return e;
}

struct Candidate {
  Pose pose;
  double rms = std::numeric_limits<double>::infinity();
  RefinedPose refined;
  bool refined_ok = false;
  bool valid = false;
};

// Unit normal of (nearly) coplanar points: the cross product of the centred point farthest from
// the centroid with the one spanning the largest area with it.
Eigen::Vector3d plane_normal(const Eigen::Matrix3Xd& X) {
  const Eigen::Vector3d c = X.rowwise().mean();
  Eigen::Index far = 0;
  (X.colwise() - c).colwise().squaredNorm().maxCoeff(&far);
  const Eigen::Vector3d a = X.col(far) - c;
  Eigen::Vector3d best = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 0; i < X.cols(); ++i) {
    const Eigen::Vector3d n = a.cross(X.col(i) - c);
    if (n.squaredNorm() > best.squaredNorm()) best = n;
  }
  return best.normalized();
}

// The largest cost (sum of squared errors) of a branch that is still plausible beside a best
// fit of cost `best` on n points: within ambiguity_ratio in RMS and within ambiguity_chi2 noise
// variances (estimated from the best fit) in cost.
double plausible_cost(double best, Eigen::Index n, const EstimatePoseOptions& o) {
  const double by_ratio = o.ambiguity_ratio * o.ambiguity_ratio * best;
  const double by_chi2 = best + o.ambiguity_chi2 * best / double(2 * n - 6);
  return std::min(by_ratio, by_chi2) + 1e-9 * (1 + best);
}

// Throws InvalidInput for inputs no estimate can come from (a programming error, not a bad view).
void check_inputs(const Eigen::Matrix3Xd& X, const Eigen::Matrix2Xd& image, const EstimatePoseOptions& o,
                  const std::optional<Pose>& previous) {
  if (X.cols() != image.cols())
    throw InvalidInput("estimate_pose: object and image points differ in number (" + std::to_string(X.cols()) +
                       " vs " + std::to_string(image.cols()) + ")");
  if (!(o.ambiguity_ratio >= 1)) throw InvalidInput("estimate_pose: ambiguity_ratio must be >= 1");
  if (!(o.ambiguity_chi2 > 0)) throw InvalidInput("estimate_pose: ambiguity_chi2 must be positive");
  if (!(o.refine_alternative_ratio >= 1)) throw InvalidInput("estimate_pose: refine_alternative_ratio must be >= 1");
  if (!(o.max_rms_px > 0)) throw InvalidInput("estimate_pose: max_rms_px must be positive");
  if (!(o.refinement.loss_scale_px > 0)) throw InvalidInput("estimate_pose: loss_scale_px must be positive");
  if (previous && (!previous->R.allFinite() || !previous->t.allFinite()))
    throw InvalidInput("estimate_pose: previous pose must be finite");
}

// The failure for points no pose can be estimated from (too few, not finite, repeated,
// collinear), nullopt where they will do; `coplanar` says whether the object points are.
std::optional<PoseEstimate> unusable_points(const Eigen::Matrix3Xd& X, const Eigen::Matrix2Xd& image,
                                            const EstimatePoseOptions& o, bool& coplanar) {
  const Eigen::Index n = X.cols();
  if (n < 4) return fail(PoseStatus::too_few_points, "needs at least 4 points, got " + std::to_string(n));
  if (!X.allFinite() || !image.allFinite()) return fail(PoseStatus::not_finite, "points must be finite");
  if (count_repeated(X) > 0) return fail(PoseStatus::repeated_points, "repeated object points");
  if (count_repeated(image) > 0) return fail(PoseStatus::repeated_points, "repeated image points");
  bool collinear = false;
  collinear_coplanar(X, 1e-3, o.planar_tolerance, &collinear, &coplanar);
  if (collinear) return fail(PoseStatus::collinear_points, "object points are collinear");
  if (spread(image, 1e-3) < Spread::plane) return fail(PoseStatus::collinear_points, "image points are collinear");
  return std::nullopt;
}

// Where the second branch's refinement stops early: when it cannot come near or has run into the
// first one's basin: (1) after two LM steps (nearly all of LM's work) its cost is still not
// plausible beside the first one's (plausible_cost): it stays the partly refined alternative; (2)
// a step puts its plane normal nearer the first branch's normal than that normal's mirror about
// the line of sight: it is on its way to the same optimum, which is then the alternative too.
detail::EarlyStop early_stop_beside(const Candidate& first, const Eigen::Matrix3Xd& X, const EstimatePoseOptions& o) {
  detail::EarlyStop stop;
  const Eigen::Index n = X.cols();
  stop.after_iterations = 2;
  stop.cost_above = plausible_cost(first.rms * first.rms * double(n), n, o);
  const Eigen::Vector3d u = plane_normal(X);
  const Pose& p0 = first.pose;
  const Eigen::Vector3d sight = (p0.R * X.rowwise().mean() + p0.t).normalized();
  stop.plane_normal = u;
  stop.toward = p0.R * u;
  stop.away = 2 * stop.toward.dot(sight) * sight - stop.toward;
  return stop;
}

// POSIT's branches refined (the second only where it is near enough the first to matter); an
// ambiguous alternative of its own is refined in full. Adds the iterations to out.
void refine_branches(Candidate c[2], const Eigen::Matrix3Xd& X, const Eigen::Matrix2Xd& ideal, const Camera& cam,
                     const EstimatePoseOptions& o, const std::optional<Pose>& previous, PoseEstimate& out) {
  const double refine_ratio = previous ? o.ambiguity_ratio : o.refine_alternative_ratio;
  const bool try_both = c[1].valid && c[1].rms <= refine_ratio * c[0].rms + 1e-9;
  for (int b = 0; b < (try_both ? 2 : 1); ++b) {
    detail::EarlyStop stop;
    if (b == 1 && c[0].refined_ok && !previous) stop = early_stop_beside(c[0], X, o);
    c[b].refined = detail::refine_pose_ideal(X, ideal, cam, c[b].pose, o.refinement, &stop);
    out.refine_iterations += c[b].refined.iterations;
    if (stop.reason == detail::EarlyStop::Reason::not_competitive && c[b].refined.in_front) {
      c[b].pose = c[b].refined.pose;
      c[b].rms = c[b].refined.rms_px;
      continue;
    }
    if (stop.reason == detail::EarlyStop::Reason::crossed) {
      c[1] = c[0];
      continue;
    }
    if (!c[b].refined.in_front) continue;
    c[b].refined_ok = true;
    c[b].pose = c[b].refined.pose;
    c[b].rms = c[b].refined.rms_px;
  }
}

// The estimate's status: every point in front of the camera, finite, within max_rms_px, converged.
void set_status(const Eigen::Matrix3Xd& X, const EstimatePoseOptions& o, bool converged, PoseEstimate& out) {
  for (Eigen::Index i = 0; i < X.cols(); ++i)
    if (!((out.pose.R * X.col(i) + out.pose.t).z() > 0)) {
      out.status = PoseStatus::behind_camera;
      out.message = "the pose puts object point " + std::to_string(i) + " behind the camera";
      return;
    }
  if (!std::isfinite(out.rms_px) || !out.pose.R.allFinite() || !out.pose.t.allFinite()) {
    out.status = PoseStatus::not_converged;
    out.message = "the estimate is not finite";
  } else if (out.rms_px > o.max_rms_px) {
    out.status = PoseStatus::poor_fit;
    out.message = "reprojection RMS " + std::to_string(out.rms_px) + " px exceeds max_rms_px";
  } else if (!converged) {
    out.status = PoseStatus::not_converged;
    out.message = "refinement did not converge";
  } else {
    out.status = PoseStatus::ok;
  }
}

}  // namespace

PoseEstimate estimate_pose(const Eigen::Matrix3Xd& X, const Eigen::Matrix2Xd& image, const Camera& cam,
                           const EstimatePoseOptions& o, const std::optional<Pose>& previous) {
  check_inputs(X, image, o, previous);
  const Eigen::Index n = X.cols();
  bool coplanar = false;
  if (std::optional<PoseEstimate> refused = unusable_points(X, image, o, coplanar)) return std::move(*refused);

  // Without distortion the ideal pixels are the image points themselves (no copy).
  const bool distorted = cam.distortion.any();
  Eigen::Matrix2Xd normal(2, n), undistorted;
  if (distorted) undistorted.resize(2, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector2d m = cam.normalised(image.col(i));
    normal.col(i) = distorted ? cam.undistort(m) : m;  // (undistort is the identity without distortion)
    if (distorted) undistorted.col(i) = cam.pixel(normal.col(i));
  }
  const Eigen::Matrix2Xd& ideal = distorted ? undistorted : image;

  PoseEstimate out;
  out.coplanar = coplanar;
  const PositResult pr = out.coplanar ? detail::posit_coplanar_normalised(X, normal, cam.fx, cam.fy, o.posit)
                                      : detail::posit_normalised(X, normal, cam.fx, cam.fy, o.posit);
  if (!pr.branches[0].valid)
    return fail(PoseStatus::behind_camera, "no POSIT branch puts every point in front of the camera");
  out.posit_iterations = pr.branches[0].iterations + pr.branches[1].iterations;

  Candidate c[2];
  for (int b = 0; b < 2; ++b) {
    if (!pr.branches[b].valid) continue;
    c[b].valid = true;
    c[b].pose = pr.branches[b].pose;
    c[b].rms = pr.branches[b].rms_px;
  }
  if (o.refine) refine_branches(c, X, ideal, cam, o, previous, out);
  int best = (c[1].valid && c[1].rms < c[0].rms) ? 1 : 0;
  const int other = 1 - best;
  out.ambiguous = c[other].valid && c[other].rms * c[other].rms * double(n) <=
                                       plausible_cost(c[best].rms * c[best].rms * double(n), n, o);
  if (out.ambiguous && previous) {
    const double d_best = rotation_angle_deg(previous->R, c[best].pose.R);
    const double d_other = rotation_angle_deg(previous->R, c[other].pose.R);
    if (d_other < d_best) best = other;
  }
  Candidate& chosen = c[best];
  const Candidate& alt = c[1 - best];
  out.pose = chosen.pose;
  if (alt.valid) {
    out.has_alternative = true;
    out.alternative = alt.pose;
    out.alternative_rms_px = alt.rms;
  }
  if (chosen.refined_ok) {
    out.errors_px = std::move(chosen.refined.errors_px);
    out.rms_px = chosen.refined.rms_px;
    out.covariance = o.refinement.covariance ? chosen.refined.covariance : detail::pose_covariance(chosen.refined);
  } else {
    const Eigen::Matrix2Xd r = detail::residuals(X, ideal, cam, out.pose);
    out.errors_px = r.colwise().norm().transpose();
    out.rms_px = std::sqrt(r.squaredNorm() / double(n));
  }
  set_status(X, o, o.refine ? (chosen.refined_ok && chosen.refined.converged) : pr.branches[best].converged, out);
  return out;
}

}  // namespace semtwin::geometry
