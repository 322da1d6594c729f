// The camera's pose from a calibration target seen at several known configurations of a carrier
// (the stage moving the marker past a fixed camera, or a robot carrying the camera): the AX = XB
// (hand-eye) problem. OpenCV's calibrateHandEye gives the start; a joint least squares over
// every corner of every view (both unknown poses at once, the camera's intrinsics fixed) refines
// it and gives the poses' 1-sigma uncertainty and residuals.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "calibration/board_views.hpp"
#include "geometry/camera.hpp"

namespace semtwin::calibration {

// Who carries the camera. Fixed: the camera stands in the base (the chamber) and the target rides
// on the hand (the stage), as in the SEM. On hand: the camera rides on the hand, the target stands
// in the base (ViSP's eye-in-hand data set).
enum class Mounting { camera_fixed, camera_on_hand };

struct HandEyeView {
  BoardView board;                  // the target's corners in this view
  Eigen::Isometry3d base_from_hand;  // from the carrier's kinematics (mm)
};

struct HandEyeOptions {
  int min_views = 3;
  double min_turn_deg = 5;       // a motion counts as a turn above this
  double min_axis_spread_deg = 10;  // the turns' axes must differ by this much
  // Refine the intrinsics (fx fy cx cy, distortion) with the poses: the carrier's known motions
  // tie every view together, where an intrinsics-only calibration estimates a pose per view.
  bool refine_intrinsics = false;
};

struct PoseSigma {
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();  // of the position, in the parent frame
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();    // about the parent frame's axes
};

struct HandEye {
  Mounting mounting = Mounting::camera_fixed;
  // camera_fixed: base_from_camera and hand_from_target; camera_on_hand: hand_from_camera and
  // base_from_target.
  Eigen::Isometry3d mount_from_camera = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d carrier_from_target = Eigen::Isometry3d::Identity();
  PoseSigma sigma_camera, sigma_target;
  geometry::Camera camera;  // the intrinsics used (refined, with refine_intrinsics)
  std::array<double, 4> sigma_K{};          // with refine_intrinsics: fx fy cx cy (px)
  std::array<double, 5> sigma_distortion{};  // and k1 k2 p1 p2 k3
  // The closed-form start (OpenCV's calibrateHandEye, the best of its solvers on reprojection).
  Eigen::Isometry3d start_mount_from_camera = Eigen::Isometry3d::Identity();
  std::string start_method;
  double rms_px = 0;                 // every corner through the solved chain
  std::vector<std::string> views_used, views_without_board;
  std::vector<double> view_rms_px;
  // Per view: the target's pose found in that view alone (PnP) against the one the solved chain
  // predicts, as ViSP reports its residuals.
  std::vector<double> view_translation_mm, view_rotation_deg;
};

// Throws InvalidInput for fewer than min_views views with the target found, for motions that do
// not turn about two different axes (the rotation about the one axis would be undetermined),
// and for a corner count that does not fit the board.
HandEye calibrate_hand_eye(const std::vector<HandEyeView>& views, const Board& board, const geometry::Camera& camera,
                           Mounting mounting, const HandEyeOptions& options = {});
// Any planar or solid target of at least 4 known points (mm, in the target's frame), seen in each
// view in that order (a tag's four corners, say).
HandEye calibrate_hand_eye(const std::vector<HandEyeView>& views, const std::vector<cv::Point3f>& target_mm,
                           const geometry::Camera& camera, Mounting mounting, const HandEyeOptions& options = {});

}  // namespace semtwin::calibration
