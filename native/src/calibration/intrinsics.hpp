// The camera's intrinsics (K and OpenCV's five distortion coefficients) from chessboard views,
// with each parameter's 1-sigma uncertainty and the reprojection residuals. The estimate is
// OpenCV's calibrateCamera; the uncertainty, the residual figures and the checks that refuse bad
// sets of views (too few, all alike) are computed here.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "calibration/board_views.hpp"

namespace semtwin::calibration {

struct IntrinsicsOptions {
  int min_views = 4;              // views with the board found
  double min_view_spread_deg = 10;  // the board must turn by this much between some two views
  bool fix_aspect_ratio = false;  // fy / fx held at its initial value (OpenCV's CALIB_FIX_ASPECT_RATIO)
};

struct Intrinsics {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  std::array<double, 5> distortion{};  // k1 k2 p1 p2 k3 (OpenCV's order)
  // 1 sigma of fx, fy, cx, cy (px) and of k1 k2 p1 p2 k3, from the residuals' spread and the
  // Jacobian of the whole problem (every view's pose estimated with them).
  std::array<double, 4> sigma_K{};
  std::array<double, 5> sigma_distortion{};
  double rms_px = 0;  // over every corner of every view used: sqrt(mean |residual|^2)
  cv::Size image_size;
  std::vector<std::string> views_used, views_without_board;
  std::vector<double> view_rms_px;                       // per view used
  std::vector<Eigen::Isometry3d> camera_from_board;      // per view used, mm
  double view_spread_deg = 0;  // the largest angle between two views' board normals
};

// Throws InvalidInput when fewer than min_views views show the board (naming the images where it
// was not found and what to check), when the views are all alike (the board never turned by
// min_view_spread_deg: the focal length cannot be told from the distance), or when the views' image
// sizes differ.
Intrinsics calibrate_intrinsics(const std::vector<BoardView>& views, const Board& board,
                                const IntrinsicsOptions& options = {});

}  // namespace semtwin::calibration
