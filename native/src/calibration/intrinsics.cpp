#include "calibration/intrinsics.hpp"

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

std::string listed(const std::vector<std::string>& names, std::size_t at_most = 5) {
  std::ostringstream s;
  for (std::size_t i = 0; i < names.size() && i < at_most; ++i) s << (i ? ", " : "") << names[i];
  if (names.size() > at_most) s << " and " << names.size() - at_most << " more";
  return s.str();
}

double largest_normal_angle_deg(const std::vector<Eigen::Isometry3d>& camera_from_board) {
  double widest = 0;
  for (std::size_t a = 0; a < camera_from_board.size(); ++a)
    for (std::size_t b = a + 1; b < camera_from_board.size(); ++b) {
      const double c = camera_from_board[a].linear().col(2).dot(camera_from_board[b].linear().col(2));
      widest = std::max(widest, std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / M_PI);
    }
  return widest;
}

// The views where the board was found (their corners returned, their names in out.views_used,
// the image size in out.image_size); refuses (InvalidInput) corners of another board, images of
// another size, and too few views.
std::vector<std::vector<cv::Point2f>> usable_views(const std::vector<BoardView>& views, const Board& board,
                                                   const IntrinsicsOptions& options, Intrinsics& out) {
  std::vector<std::vector<cv::Point2f>> image_points;
  for (const BoardView& v : views) {
    if (!v.found) {
      out.views_without_board.push_back(v.source);
      continue;
    }
    if (v.corners_px.size() != static_cast<std::size_t>(board.columns * board.rows))
      throw InvalidInput(v.source + ": " + std::to_string(v.corners_px.size()) + " corners for a " +
                         std::to_string(board.columns) + "x" + std::to_string(board.rows) + " board");
    if (!out.views_used.empty() && v.image_size != out.image_size)
      throw InvalidInput(v.source + ": its size " + std::to_string(v.image_size.width) + "x" +
                         std::to_string(v.image_size.height) + " differs from " + out.views_used.front() + "'s " +
                         std::to_string(out.image_size.width) + "x" + std::to_string(out.image_size.height) +
                         ": calibrate one camera at one resolution");
    out.image_size = v.image_size;
    out.views_used.push_back(v.source);
    image_points.push_back(v.corners_px);
  }
  const std::string board_text = std::to_string(board.columns) + "x" + std::to_string(board.rows);
  if (out.views_used.empty())
    throw InvalidInput("no " + board_text + " chessboard found in any of the " + std::to_string(views.size()) +
                       " images (" + listed(out.views_without_board) +
                       "): check --board (inner corners, columns x rows, not squares) and that the whole board "
                       "is in view");
  if (static_cast<int>(out.views_used.size()) < options.min_views)
    throw InvalidInput("too few views: the " + board_text + " board was found in " +
                       std::to_string(out.views_used.size()) + " image(s), at least " +
                       std::to_string(options.min_views) + " are needed" +
                       (out.views_without_board.empty() ? std::string()
                                                        : " (not found in " + listed(out.views_without_board) + ")") +
                       ": add views of the whole board, tilted different ways");
  return image_points;
}

// A plane seen square-on from several distances fixes f only together with the distance: the
// board must turn between views (out.view_spread_deg). Checked before the uncertainty, whose
// matrix would be singular.
void check_view_spread(const IntrinsicsOptions& options, Intrinsics& out) {
  out.view_spread_deg = largest_normal_angle_deg(out.camera_from_board);
  if (out.view_spread_deg < options.min_view_spread_deg) {
    std::ostringstream s;
    s.precision(3);
    s << "views all alike (degenerate): the board's orientation differs by at most " << out.view_spread_deg
      << " deg between the " << out.views_used.size() << " views, at least " << options.min_view_spread_deg
      << " deg is needed: tilt the board (or the camera) by 20-40 deg about different axes between views";
    throw InvalidInput(s.str());
  }
}

// The calibrated camera and its views, as calibrateCamera left them.
struct CalibratedViews {
  const std::vector<std::vector<cv::Point3f>>& object_points;
  const std::vector<std::vector<cv::Point2f>>& image_points;
  const std::vector<cv::Mat>& rvecs;
  const std::vector<cv::Mat>& tvecs;
  const cv::Mat& K;
  const cv::Mat& dist;
};

// The intrinsics' 1-sigma (out.sigma_K, out.sigma_distortion) and the residuals (out.rms_px,
// out.view_rms_px). Residuals and the Jacobian of every corner over the intrinsics (fx fy cx cy
// k1 k2 p1 p2 k3) and the view's pose; the normal matrix of the whole problem gives the
// intrinsics' covariance (their block of its inverse), scaled by the residuals' variance.
void intrinsics_uncertainty(const CalibratedViews& c, const IntrinsicsOptions& options, Intrinsics& out) {
  const int n_views = static_cast<int>(c.rvecs.size());
  const double aspect = c.K.at<double>(1, 1) / c.K.at<double>(0, 0);
  const int n_intr = options.fix_aspect_ratio ? 8 : 9;  // fx and fy tied: one focal parameter
  const int n_params = n_intr + 6 * n_views;
  Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(n_params, n_params);
  double squared_sum = 0;
  std::size_t n_points = 0;
  for (int v = 0; v < n_views; ++v) {
    std::vector<cv::Point2f> projected;
    cv::Mat jac;
    cv::projectPoints(c.object_points[v], c.rvecs[v], c.tvecs[v], c.K, c.dist, projected, jac);
    Eigen::MatrixXd J_cv;
    cv::cv2eigen(jac, J_cv);  // 2N x 15: rotation 3, translation 3, f 2, c 2, distortion 5
    const Eigen::Index rows = J_cv.rows();
    Eigen::MatrixXd J(rows, n_intr + 6);
    if (options.fix_aspect_ratio) {
      J.col(0) = J_cv.col(6) + aspect * J_cv.col(7);
      J.middleCols(1, 7) = J_cv.middleCols(8, 7);
    } else {
      J.leftCols(9) = J_cv.middleCols(6, 9);
    }
    J.rightCols(6) = J_cv.leftCols(6);
    double view_sum = 0;
    for (std::size_t k = 0; k < projected.size(); ++k) {
      const double dx = projected[k].x - c.image_points[v][k].x, dy = projected[k].y - c.image_points[v][k].y;
      view_sum += dx * dx + dy * dy;
    }
    squared_sum += view_sum;
    n_points += projected.size();
    out.view_rms_px.push_back(std::sqrt(view_sum / static_cast<double>(projected.size())));
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const int at = n_intr + 6 * v;
    normal.topLeftCorner(n_intr, n_intr) += JtJ.topLeftCorner(n_intr, n_intr);
    normal.block(0, at, n_intr, 6) += JtJ.topRightCorner(n_intr, 6);
    normal.block(at, 0, 6, n_intr) += JtJ.bottomLeftCorner(6, n_intr);
    normal.block(at, at, 6, 6) += JtJ.bottomRightCorner(6, 6);
  }
  out.rms_px = std::sqrt(squared_sum / static_cast<double>(n_points));
  const double dof = 2.0 * static_cast<double>(n_points) - n_params;
  if (dof <= 0) throw InvalidInput("too few views: more unknowns than measured corner coordinates");
  const double variance = squared_sum / dof;
  // Scaled to a unit diagonal first: the parameters' units differ by orders of magnitude (px for f,
  // r^6 for k3), and the rank test must see the geometry, not the units.
  const Eigen::VectorXd scale = normal.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd scaled = scale.asDiagonal() * normal * scale.asDiagonal();
  Eigen::FullPivLU<Eigen::MatrixXd> lu(scaled);
  lu.setThreshold(1e-10);
  if (lu.rank() < n_params)
    throw InvalidInput("views all alike (degenerate): the views leave some intrinsics undetermined; tilt the "
                       "board by 20-40 deg about different axes and cover the image's corners");
  const Eigen::MatrixXd inverse = scale.asDiagonal() * lu.inverse() * scale.asDiagonal();
  const Eigen::MatrixXd covariance = variance * inverse.topLeftCorner(n_intr, n_intr);
  Eigen::VectorXd sigma = covariance.diagonal().cwiseSqrt();
  if (options.fix_aspect_ratio) {  // back to fx, fy, cx, ... with fy = aspect * fx
    Eigen::VectorXd full(9);
    full << sigma(0), aspect * sigma(0), sigma.tail(7);
    sigma = full;
  }
  for (int i = 0; i < 4; ++i) out.sigma_K[i] = sigma(i);
  for (int i = 0; i < 5; ++i) out.sigma_distortion[i] = sigma(4 + i);
}

}  // namespace

Intrinsics calibrate_intrinsics(const std::vector<BoardView>& views, const Board& board,
                                const IntrinsicsOptions& options) {
  board.check();
  check_board_size(views, board);
  Intrinsics out;
  const std::vector<std::vector<cv::Point2f>> image_points = usable_views(views, board, options, out);
  const std::vector<std::vector<cv::Point3f>> object_points(image_points.size(), board.corners_mm());
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F), dist = cv::Mat::zeros(5, 1, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
  const int flags = options.fix_aspect_ratio ? cv::CALIB_FIX_ASPECT_RATIO : 0;
  cv::calibrateCamera(object_points, image_points, out.image_size, K, dist, rvecs, tvecs, flags);
  for (std::size_t i = 0; i < rvecs.size(); ++i) out.camera_from_board.push_back(isometry_from_cv(rvecs[i], tvecs[i]));
  check_view_spread(options, out);
  intrinsics_uncertainty({object_points, image_points, rvecs, tvecs, K, dist}, options, out);
  cv::cv2eigen(K, out.K);
  for (int i = 0; i < 5; ++i) out.distortion[i] = dist.at<double>(i);
  return out;
}

}  // namespace semtwin::calibration
