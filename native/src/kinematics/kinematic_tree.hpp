// Forward kinematics of the joint tree of any set-up, with limit checks and step quantisation.
// A configuration holds one value per movable joint, in joint_names() order, in mm or degrees.
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

#include "setup/setup.hpp"

namespace semtwin {

using Configuration = Eigen::VectorXd;

class KinematicTree {
 public:
  explicit KinematicTree(const Setup& setup);

  const std::vector<std::string>& joint_names() const { return joint_names_; }
  const std::vector<std::string>& body_names() const { return body_names_; }
  const std::vector<std::string>& frame_names() const { return frame_names_; }
  // Index of a movable joint in a configuration; throws InvalidInput for an unknown name.
  int joint_index(const std::string& name) const;
  const Joint& joint(int index) const { return joints_[movable_[index]]; }
  int dof() const { return static_cast<int>(movable_.size()); }

  Configuration home() const;
  // `base` with the named joints replaced; throws InvalidInput for unknown names.
  Configuration with(const Configuration& base, const std::map<std::string, double>& values) const;

  // Throws InvalidInput naming the first joint whose value is not finite or lies outside its limits
  // (a wrapping joint accepts any finite value).
  void check_limits(const Configuration& q) const;
  // Full-turn joints brought into [lower, lower + 360); other values unchanged.
  Configuration wrapped(const Configuration& q) const;
  // Each value wrapped (full-turn joints) and snapped to its joint's step grid, k * step,
  // never beyond the limits. Call check_limits first: out-of-range values are clamped here.
  Configuration quantised(const Configuration& q) const;
  // check_limits, then quantised: what every path that moves the twin should apply.
  Configuration validated(const Configuration& q) const;

  // chamber_from_body for every body, in body_names() order.
  std::vector<Eigen::Isometry3d> chamber_from_bodies(const Configuration& q) const;
  Eigen::Isometry3d chamber_from_body(const std::string& body, const Configuration& q) const;
  Eigen::Isometry3d chamber_from_frame(const std::string& frame, const Configuration& q) const;
  // The camera's pose in OpenCV's camera frame (x right, y down, z forward).
  Eigen::Isometry3d chamber_from_camera(const Configuration& q) const;
  // A frame in the camera's (for the marker: camera_from_marker, what the mapping measures).
  Eigen::Isometry3d camera_from_frame(const std::string& frame, const Configuration& q) const;

  // How far a frame moves between two configurations: its origin (mm) and its turn (degrees).
  struct Displacement {
    double mm, deg;
  };
  Displacement displacement(const std::string& frame, const Configuration& a, const Configuration& b) const;

  // Names of the movable joints between the chamber and a frame, root first: the joints whose
  // values move it (for the marker: the stage's).
  std::vector<std::string> joints_moving(const std::string& frame) const;

  // Jacobian of a frame's pose with respect to the chosen joints (indices into a configuration):
  // rows 0-2 the origin's velocity in the chamber (mm per joint unit), rows 3-5 the angular velocity
  // (rad per joint unit). Joint units are mm or degrees.
  Eigen::Matrix<double, 6, Eigen::Dynamic> frame_jacobian(const std::string& frame, const Configuration& q,
                                                          const std::vector<int>& joints) const;

 private:
  int body_index(const std::string& body) const;
  void check_size(const Configuration& q) const;

  std::vector<Joint> joints_;       // parents first
  std::vector<int> joint_child_;    // body index of each joint's child
  std::vector<int> joint_parent_;   // body index of each joint's parent
  std::vector<int> movable_;        // joints_ index of each configuration entry
  std::vector<int> value_of_joint_; // configuration index of each joint, -1 if fixed
  std::vector<std::string> joint_names_, body_names_, frame_names_;
  std::vector<Frame> frames_;
  Camera camera_;
};

}  // namespace semtwin
