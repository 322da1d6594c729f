#include "calibration/hand_eye.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <sstream>

#include "calibration/pose_conversions.hpp"
#include "core/error.hpp"

namespace semtwin::calibration {
namespace {

constexpr double kDeg = 180.0 / M_PI;

double angle_deg(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle() * kDeg; }

// Rotation and translation perturbed apart (rotation about the parent's axes, about the pose's
// own origin): the sigmas then read as "where the camera is" and "how it is turned".
Eigen::Isometry3d perturbed(const Eigen::Isometry3d& pose, const Eigen::Matrix<double, 6, 1>& d) {
  Eigen::Isometry3d out = pose;
  out.linear() = rotation_from_vector(d.head<3>()) * pose.linear();
  out.translation() += d.tail<3>();
  return out;
}

// Intrinsics moved by d: fx fy cx cy (px), k1 k2 p1 p2 k3.
geometry::Camera moved(const geometry::Camera& c, const Eigen::Matrix<double, 9, 1>& d) {
  geometry::Camera out = c;
  out.fx += d(0), out.fy += d(1), out.cx += d(2), out.cy += d(3);
  out.distortion.k1 += d(4), out.distortion.k2 += d(5), out.distortion.p1 += d(6), out.distortion.p2 += d(7);
  out.distortion.k3 += d(8);
  return out;
}

struct State {
  Eigen::Isometry3d Z, W;
  geometry::Camera camera;
};

struct Problem {
  std::vector<cv::Point3f> target;
  std::vector<Eigen::Isometry3d> motion;  // camera_from_target_i = Z^-1 * motion_i * W
  std::vector<const std::vector<cv::Point2f>*> corners;
  int parameters = 12;                    // both poses; 21 with the intrinsics

  State stepped(const State& s, const Eigen::VectorXd& d) const {
    State out{perturbed(s.Z, d.segment<6>(0)), perturbed(s.W, d.segment<6>(6)), s.camera};
    if (parameters == 21) out.camera = moved(s.camera, d.segment<9>(12));
    return out;
  }

  Eigen::VectorXd residuals(const State& s) const {
    Eigen::VectorXd r(static_cast<Eigen::Index>(2 * target.size() * motion.size()));
    Eigen::Index k = 0;
    const Eigen::Isometry3d camera_from_mount = s.Z.inverse();
    for (std::size_t v = 0; v < motion.size(); ++v) {
      const Eigen::Isometry3d camera_from_target = camera_from_mount * motion[v] * s.W;
      for (std::size_t i = 0; i < target.size(); ++i) {
        const Eigen::Vector3d c = camera_from_target * Eigen::Vector3d(target[i].x, target[i].y, target[i].z);
        const Eigen::Vector2d px = s.camera.pixel(s.camera.distort({c.x() / c.z(), c.y() / c.z()}));
        r(k++) = px.x() - (*corners[v])[i].x;
        r(k++) = px.y() - (*corners[v])[i].y;
      }
    }
    return r;
  }

  Eigen::MatrixXd jacobian(const State& s) const {
    Eigen::MatrixXd J(static_cast<Eigen::Index>(2 * target.size() * motion.size()), parameters);
    for (int p = 0; p < parameters; ++p) {
      // Central differences: 1e-6 rad, 1e-4 mm, 1e-3 px and 1e-7 for the distortion terms are far
      // below the solution's own uncertainty.
      const double h = p < 12 ? (p % 6 < 3 ? 1e-6 : 1e-4) : (p < 16 ? 1e-3 : 1e-7);
      Eigen::VectorXd d = Eigen::VectorXd::Zero(parameters);
      d(p) = h;
      J.col(p) = (residuals(stepped(s, d)) - residuals(stepped(s, -d))) / (2 * h);
    }
    return J;
  }
};

PoseSigma sigma_of(const Eigen::MatrixXd& covariance, int at) {
  PoseSigma s;
  for (int i = 0; i < 3; ++i) {
    s.rotation_deg(i) = std::sqrt(covariance(at + i, at + i)) * kDeg;
    s.translation_mm(i) = std::sqrt(covariance(at + 3 + i, at + 3 + i));
  }
  return s;
}

// Each view where the board was found into the problem (its carrier motion and corners), with the
// target's pose from PnP alone (returned); the others listed in out.views_without_board.
std::vector<Eigen::Isometry3d> add_views(const std::vector<HandEyeView>& views, const geometry::Camera& camera,
                                         Mounting mounting, Problem& problem, HandEye& out) {
  const cv::Mat K = [&] {
    cv::Mat k;
    cv::eigen2cv(Eigen::Matrix3d(camera.matrix()), k);
    return k;
  }();
  const auto& d = camera.distortion;
  const cv::Mat dist = (cv::Mat_<double>(5, 1) << d.k1, d.k2, d.p1, d.p2, d.k3);
  std::vector<Eigen::Isometry3d> camera_from_target;  // per view, PnP alone
  for (const HandEyeView& v : views) {
    if (!v.board.found) {
      out.views_without_board.push_back(v.board.source);
      continue;
    }
    if (v.board.corners_px.size() != problem.target.size())
      throw InvalidInput(v.board.source + ": " + std::to_string(v.board.corners_px.size()) + " image points for " +
                         std::to_string(problem.target.size()) + " target points");
    if (!v.base_from_hand.matrix().allFinite()) throw InvalidInput(v.board.source + ": its carrier pose is not finite");
    cv::Mat rvec, tvec;
    cv::solvePnP(problem.target, v.board.corners_px, K, dist, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE);
    camera_from_target.push_back(isometry_from_cv(rvec, tvec));
    out.views_used.push_back(v.board.source);
    problem.motion.push_back(mounting == Mounting::camera_fixed ? v.base_from_hand : v.base_from_hand.inverse());
    problem.corners.push_back(&v.board.corners_px);
  }
  return camera_from_target;
}

// Each pair of views' relative motion turns about some axis; with every axis alike (or no turn at
// all) the rotation about it, and the position along it, stay unknown: refused (InvalidInput).
void check_turns(const Problem& problem, const HandEyeOptions& options) {
  const std::size_t n = problem.motion.size();
  std::vector<Eigen::Vector3d> axes;
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b) {
      const Eigen::AngleAxisd turn(Eigen::Matrix3d(problem.motion[a].linear().transpose() * problem.motion[b].linear()));
      if (turn.angle() * kDeg > options.min_turn_deg) axes.push_back(turn.axis());
    }
  double spread = 0;
  for (std::size_t a = 0; a < axes.size(); ++a)
    for (std::size_t b = a + 1; b < axes.size(); ++b)
      spread = std::max(spread, std::acos(std::min(1.0, std::abs(axes[a].dot(axes[b])))) * kDeg);
  if (spread < options.min_axis_spread_deg) {
    std::ostringstream s;
    s.precision(3);
    s << "views all alike (degenerate): the " << n << " configurations "
      << (axes.empty() ? "never turn the carrier by more than " + std::to_string(int(options.min_turn_deg)) + " deg"
                       : "turn it about one axis only (axes within " + std::to_string(spread).substr(0, 4) + " deg)")
      << ": the camera's pose needs turns about two different axes (e.g. stage.rz and stage.tilt)";
    throw InvalidInput(s.str());
  }
}

// The target's pose on the carrier for a camera pose Z: every view's chain, averaged (rotations
// through their quaternions' mean).
Eigen::Isometry3d target_for(const Problem& problem, const std::vector<Eigen::Isometry3d>& camera_from_target,
                             const Eigen::Isometry3d& Z) {
  const std::size_t n = problem.motion.size();
  Eigen::Vector3d t_sum = Eigen::Vector3d::Zero();
  Eigen::Vector4d q_sum = Eigen::Vector4d::Zero();
  for (std::size_t v = 0; v < n; ++v) {
    const Eigen::Isometry3d w = problem.motion[v].inverse() * Z * camera_from_target[v];
    Eigen::Quaterniond q(w.linear());
    if (q_sum.dot(q.coeffs()) < 0) q.coeffs() *= -1;
    q_sum += q.coeffs();
    t_sum += w.translation();
  }
  Eigen::Isometry3d W = Eigen::Isometry3d::Identity();
  W.linear() = Eigen::Quaterniond(q_sum.normalized()).toRotationMatrix();
  W.translation() = t_sum / static_cast<double>(n);
  return W;
}

// The start: OpenCV's closed-form solvers on (carrier motions, target in camera), each giving Z
// with gripper_i * Z * camera_from_target_i = W, and W from target_for. Which solver does best
// depends on the motions (Tsai's lost 130 mm on ViSP's eye-to-hand set where Park's was within
// 1 mm): the start with the least reprojection error is kept (its name in out.start_method).
State closed_form_start(const Problem& problem, const std::vector<Eigen::Isometry3d>& camera_from_target,
                        const geometry::Camera& camera, HandEye& out) {
  std::vector<cv::Mat> R_g, t_g, R_c, t_c;
  for (std::size_t v = 0; v < problem.motion.size(); ++v) {
    cv::Mat rg, tg, Rg, rc, tc, Rc;  // each its own buffer: the vectors keep headers, not copies
    cv_from_isometry(problem.motion[v].inverse(), rg, tg);
    cv::Rodrigues(rg, Rg);
    R_g.push_back(Rg), t_g.push_back(tg);
    cv_from_isometry(camera_from_target[v], rc, tc);
    cv::Rodrigues(rc, Rc);
    R_c.push_back(Rc), t_c.push_back(tc);
  }
  const std::pair<cv::HandEyeCalibrationMethod, const char*> methods[] = {
      {cv::CALIB_HAND_EYE_TSAI, "Tsai"}, {cv::CALIB_HAND_EYE_PARK, "Park"}, {cv::CALIB_HAND_EYE_HORAUD, "Horaud"},
      {cv::CALIB_HAND_EYE_DANIILIDIS, "Daniilidis"}};
  Eigen::Isometry3d Z = Eigen::Isometry3d::Identity(), W = Eigen::Isometry3d::Identity();
  double best = INFINITY;
  for (const auto& [method, name] : methods) {
    cv::Mat R_z, t_z;
    cv::calibrateHandEye(R_g, t_g, R_c, t_c, R_z, t_z, method);
    Eigen::Matrix3d Rz;
    Eigen::Vector3d tz;
    cv::cv2eigen(R_z, Rz);
    cv::cv2eigen(t_z, tz);
    if (!Rz.allFinite() || !tz.allFinite()) continue;
    Eigen::Isometry3d z = Eigen::Isometry3d::Identity();
    z.linear() = Eigen::Quaterniond(Rz).normalized().toRotationMatrix();
    z.translation() = tz;
    const Eigen::Isometry3d w = target_for(problem, camera_from_target, z);
    const double cost = problem.residuals({z, w, camera}).squaredNorm();
    if (cost < best) best = cost, Z = z, W = w, out.start_method = name;
  }
  if (!std::isfinite(best)) throw Error("calibrate_hand_eye: no closed-form solver gave a start");
  out.start_mount_from_camera = Z;
  return State{Z, W, camera};
}

// Levenberg-Marquardt on both poses (and the intrinsics, when asked) from `state`; r and cost are
// the residuals and their squared norm at the state it ends at.
void levenberg_marquardt(const Problem& problem, State& state, Eigen::VectorXd& r, double& cost) {
  r = problem.residuals(state);
  cost = r.squaredNorm();
  double lambda = 1e-3;
  for (int it = 0; it < 100; ++it) {
    const Eigen::MatrixXd J = problem.jacobian(state);
    const Eigen::MatrixXd A = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Eigen::MatrixXd damped = A;
      damped.diagonal() += lambda * A.diagonal();
      const State next = problem.stepped(state, -damped.ldlt().solve(g));
      const Eigen::VectorXd r1 = problem.residuals(next);
      if (r1.squaredNorm() < cost) {
        const double gain = cost - r1.squaredNorm();
        state = next, r = r1, cost = r1.squaredNorm();
        lambda = std::max(lambda / 10, 1e-9);
        improved = true;
        if (gain < 1e-12 * cost) it = 100;
      } else {
        lambda *= 10;
      }
    }
    if (!improved) break;
  }
}

// The solution's sigmas from the Jacobian at it (InvalidInput where the views leave it
// undetermined), and how well each view agrees with it.
void fill_uncertainty(const Problem& problem, const State& state, const Eigen::VectorXd& r, double cost,
                      const std::vector<Eigen::Isometry3d>& camera_from_target, HandEye& out) {
  const Eigen::Index m = r.size();
  const int P = problem.parameters;
  out.rms_px = std::sqrt(cost / (static_cast<double>(m) / 2));
  const Eigen::MatrixXd J = problem.jacobian(state);
  const Eigen::MatrixXd normal = J.transpose() * J;
  const Eigen::VectorXd scale = normal.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  Eigen::FullPivLU<Eigen::MatrixXd> lu(scale.asDiagonal() * normal * scale.asDiagonal());  // unit diagonal
  lu.setThreshold(1e-10);
  if (lu.rank() < P)
    throw InvalidInput(std::string("views all alike (degenerate): the views leave the camera's pose") +
                       (P == 21 ? " or intrinsics" : "") + " undetermined; add configurations turned about other axes");
  const Eigen::MatrixXd covariance =
      cost / static_cast<double>(m - P) * (scale.asDiagonal() * lu.inverse() * scale.asDiagonal());
  out.sigma_camera = sigma_of(covariance, 0);
  out.sigma_target = sigma_of(covariance, 6);
  if (P == 21) {
    for (int i = 0; i < 4; ++i) out.sigma_K[i] = std::sqrt(covariance(12 + i, 12 + i));
    for (int i = 0; i < 5; ++i) out.sigma_distortion[i] = std::sqrt(covariance(16 + i, 16 + i));
  }
  const std::size_t per_view = 2 * problem.target.size();
  for (std::size_t v = 0; v < problem.motion.size(); ++v) {
    const Eigen::VectorXd rv = r.segment(static_cast<Eigen::Index>(v * per_view), static_cast<Eigen::Index>(per_view));
    out.view_rms_px.push_back(std::sqrt(rv.squaredNorm() / static_cast<double>(problem.target.size())));
    const Eigen::Isometry3d predicted = state.Z.inverse() * problem.motion[v] * state.W;
    out.view_translation_mm.push_back((predicted.translation() - camera_from_target[v].translation()).norm());
    out.view_rotation_deg.push_back(angle_deg(predicted.linear().transpose() * camera_from_target[v].linear()));
  }
}

}  // namespace

HandEye calibrate_hand_eye(const std::vector<HandEyeView>& views, const Board& board, const geometry::Camera& camera,
                           Mounting mounting, const HandEyeOptions& options) {
  board.check();
  std::vector<BoardView> seen;
  for (const HandEyeView& v : views) seen.push_back(v.board);
  check_board_size(seen, board);
  return calibrate_hand_eye(views, board.corners_mm(), camera, mounting, options);
}

HandEye calibrate_hand_eye(const std::vector<HandEyeView>& views, const std::vector<cv::Point3f>& target_mm,
                           const geometry::Camera& camera, Mounting mounting, const HandEyeOptions& options) {
  if (target_mm.size() < 4)
    throw InvalidInput("calibrate_hand_eye: the target needs at least 4 known points, got " +
                       std::to_string(target_mm.size()));
  HandEye out;
  out.mounting = mounting;
  Problem problem{target_mm, {}, {}, options.refine_intrinsics ? 21 : 12};
  const std::vector<Eigen::Isometry3d> camera_from_target = add_views(views, camera, mounting, problem, out);
  const std::size_t n = problem.motion.size();
  if (static_cast<int>(n) < options.min_views)
    throw InvalidInput("too few views: the target was found in " + std::to_string(n) + " view(s), at least " +
                       std::to_string(options.min_views) + " are needed: add views at other stage configurations");
  check_turns(problem, options);
  State state = closed_form_start(problem, camera_from_target, camera, out);
  Eigen::VectorXd r;
  double cost = 0;
  levenberg_marquardt(problem, state, r, cost);
  out.mount_from_camera = state.Z;
  out.carrier_from_target = state.W;
  out.camera = state.camera;
  fill_uncertainty(problem, state, r, cost, camera_from_target, out);
  return out;
}

}  // namespace semtwin::calibration
