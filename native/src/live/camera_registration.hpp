// Registering the camera at a known configuration ("zeroing" the twin).
//
// Nobody knows where a chamber camera sits to a few micrometres, and the mapping's own bias (how
// the real camera's response, blur and the light of the chamber differ from the twin's render:
// tens of micrometres along the line of sight) looks, from the mapping's side, exactly like an
// error of the camera's pose. Near the configuration registered both are the same, so frames at a
// configuration the operator knows (the stage's home, read on its scales) measure them together:
// the rigid correction C that brings the measured camera_from_marker onto the kinematic one,
//
//   kinematic camera_from_marker = C * measured camera_from_marker,
//
// applied as a corrected camera pose (body_from_camera * C), so every later frame is mapped with
// it. Several frames at rest are averaged: a single frame's noise would otherwise be frozen in.
#pragma once

#include <vector>

#include <Eigen/Geometry>

#include "geometry/pose.hpp"
#include "kinematics/kinematic_tree.hpp"
#include "setup/setup.hpp"

namespace semtwin::live {

struct CameraRegistration {
  Setup setup;                        // the set-up with the corrected camera pose
  Eigen::Isometry3d correction = Eigen::Isometry3d::Identity();  // C, in the camera frame
  Eigen::Vector3d offset_mm = Eigen::Vector3d::Zero();  // how far C moves the marker's origin at the known
                                                        // pose (camera frame: z along the line of sight)
  double rotation_deg = 0;            // C's rotation
  Eigen::Vector3d spread_mm = Eigen::Vector3d::Zero();  // per camera axis, the frames' 1 sigma about their mean
  int frames = 0;
};

// The mean of rigid poses: translations averaged, rotations by their mean quaternion (signs
// aligned to the first). Throws InvalidInput for an empty list.
geometry::Pose mean_pose(const std::vector<geometry::Pose>& poses);

// From frames mapped (their measured camera_from_marker) while the set-up stood at `known`
// (validated against the limits: throws InvalidInput out of range, or for no frames).
CameraRegistration register_camera(const Setup& setup, const Configuration& known,
                                   const std::vector<geometry::Pose>& measured_camera_from_marker);

}  // namespace semtwin::live
