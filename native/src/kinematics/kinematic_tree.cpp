#include "kinematics/kinematic_tree.hpp"

#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "geometry/pose.hpp"

namespace semtwin {

namespace {

constexpr double kDegToRad = M_PI / 180.0;

std::string describe(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

// Motion of a joint at `value` (mm or degrees), in the joint frame.
Eigen::Isometry3d joint_motion(const Joint& j, double value) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  if (j.type == JointType::Prismatic) m.translation() = j.axis * value;
  if (j.type == JointType::Revolute) m.linear() = Eigen::AngleAxisd(value * kDegToRad, j.axis).toRotationMatrix();
  return m;
}

double wrap_turn(double value, double lower) {
  double v = std::fmod(value - lower, 360.0);
  if (v < 0) v += 360.0;
  return lower + v;
}

}  // namespace

KinematicTree::KinematicTree(const Setup& setup) : joints_(setup.joints), frames_(setup.frames), camera_(setup.camera) {
  for (const Body& b : setup.bodies) body_names_.push_back(b.name);
  for (const Frame& f : frames_) frame_names_.push_back(f.name);
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    joint_child_.push_back(body_index(joints_[i].child));
    joint_parent_.push_back(body_index(joints_[i].parent));
    value_of_joint_.push_back(joints_[i].movable() ? static_cast<int>(movable_.size()) : -1);
    if (joints_[i].movable()) {
      movable_.push_back(static_cast<int>(i));
      joint_names_.push_back(joints_[i].name);
    }
  }
}

int KinematicTree::body_index(const std::string& body) const {
  for (std::size_t i = 0; i < body_names_.size(); ++i)
    if (body_names_[i] == body) return static_cast<int>(i);
  throw InvalidInput("unknown body '" + body + "'");
}

int KinematicTree::joint_index(const std::string& name) const {
  for (std::size_t i = 0; i < joint_names_.size(); ++i)
    if (joint_names_[i] == name) return static_cast<int>(i);
  std::string known;
  for (const std::string& n : joint_names_) known += (known.empty() ? "" : ", ") + n;
  throw InvalidInput("unknown joint '" + name + "' (movable joints: " + known + ")");
}

void KinematicTree::check_size(const Configuration& q) const {
  if (q.size() != dof())
    throw InvalidInput("a configuration needs " + std::to_string(dof()) + " joint values, got " +
                       std::to_string(q.size()));
}

Configuration KinematicTree::home() const {
  Configuration q(dof());
  for (int i = 0; i < dof(); ++i) q[i] = joint(i).home;
  return q;
}

Configuration KinematicTree::with(const Configuration& base, const std::map<std::string, double>& values) const {
  check_size(base);
  Configuration q = base;
  for (const auto& [name, value] : values) q[joint_index(name)] = value;
  return q;
}

void KinematicTree::check_limits(const Configuration& q) const {
  check_size(q);
  for (int i = 0; i < dof(); ++i) {
    const Joint& j = joint(i);
    if (!std::isfinite(q[i]))
      throw InvalidInput("joint '" + j.name + "': value " + describe(q[i]) + " is not a finite number");
    if (j.wraps) continue;
    const double tolerance = 1e-9 * std::max(1.0, j.upper - j.lower);
    if (q[i] < j.lower - tolerance || q[i] > j.upper + tolerance)
      throw InvalidInput("joint '" + j.name + "': " + describe(q[i]) + " " + j.unit() + " is outside its limits [" +
                         describe(j.lower) + ", " + describe(j.upper) + "] " + j.unit());
  }
}

Configuration KinematicTree::quantised(const Configuration& q) const {
  check_size(q);
  Configuration out(dof());
  for (int i = 0; i < dof(); ++i) {
    const Joint& j = joint(i);
    // The step grid is anchored at zero: an actuator's k-th step from its zero position.
    const double v = j.wraps ? wrap_turn(q[i], j.lower) : std::clamp(q[i], j.lower, j.upper);
    const double k_min = std::ceil(j.lower / j.step - 1e-9), k_max = std::floor(j.upper / j.step + 1e-9);
    double snapped = std::clamp(std::round(v / j.step), k_min, k_max) * j.step;
    if (j.wraps && snapped >= j.upper - 1e-12) snapped = j.lower;
    out[i] = snapped;
  }
  return out;
}

Configuration KinematicTree::wrapped(const Configuration& q) const {
  check_size(q);
  Configuration out = q;
  for (int i = 0; i < dof(); ++i)
    if (joint(i).wraps) out[i] = wrap_turn(q[i], joint(i).lower);
  return out;
}

Configuration KinematicTree::validated(const Configuration& q) const {
  check_limits(q);
  return quantised(q);
}

std::vector<Eigen::Isometry3d> KinematicTree::chamber_from_bodies(const Configuration& q) const {
  check_size(q);
  std::vector<Eigen::Isometry3d> poses(body_names_.size(), Eigen::Isometry3d::Identity());
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    const Joint& j = joints_[i];
    const double value = value_of_joint_[i] >= 0 ? q[value_of_joint_[i]] : 0.0;
    poses[joint_child_[i]] = poses[joint_parent_[i]] * j.parent_from_joint * joint_motion(j, value);
  }
  return poses;
}

Eigen::Isometry3d KinematicTree::chamber_from_body(const std::string& body, const Configuration& q) const {
  return chamber_from_bodies(q)[body_index(body)];
}

Eigen::Isometry3d KinematicTree::chamber_from_frame(const std::string& frame, const Configuration& q) const {
  for (const Frame& f : frames_)
    if (f.name == frame) return chamber_from_body(f.body, q) * f.body_from_frame;
  std::string known;
  for (const std::string& n : frame_names_) known += (known.empty() ? "" : ", ") + n;
  throw InvalidInput("unknown frame '" + frame + "' (frames: " + known + ")");
}

Eigen::Isometry3d KinematicTree::chamber_from_camera(const Configuration& q) const {
  return chamber_from_body(camera_.body, q) * camera_.body_from_camera;
}

Eigen::Isometry3d KinematicTree::camera_from_frame(const std::string& frame, const Configuration& q) const {
  return chamber_from_camera(q).inverse() * chamber_from_frame(frame, q);
}

KinematicTree::Displacement KinematicTree::displacement(const std::string& frame, const Configuration& a,
                                                        const Configuration& b) const {
  const Eigen::Isometry3d pa = chamber_from_frame(frame, a), pb = chamber_from_frame(frame, b);
  return {(pb.translation() - pa.translation()).norm(), geometry::rotation_angle_deg(pa.linear(), pb.linear())};
}

std::vector<std::string> KinematicTree::joints_moving(const std::string& frame) const {
  chamber_from_frame(frame, home());  // throws for an unknown frame
  int body = -1;
  for (const Frame& f : frames_)
    if (f.name == frame) body = body_index(f.body);
  std::vector<std::string> names;
  while (body > 0) {
    for (std::size_t i = 0; i < joints_.size(); ++i)
      if (joint_child_[i] == body) {
        if (joints_[i].movable()) names.insert(names.begin(), joints_[i].name);
        body = joint_parent_[i];
        break;
      }
  }
  return names;
}

Eigen::Matrix<double, 6, Eigen::Dynamic> KinematicTree::frame_jacobian(const std::string& frame,
                                                                       const Configuration& q,
                                                                       const std::vector<int>& joints) const {
  const Eigen::Vector3d point = chamber_from_frame(frame, q).translation();
  const std::vector<Eigen::Isometry3d> poses = chamber_from_bodies(q);
  // Which bodies lie on the frame's path to the root: only their joints move it.
  int body = -1;
  for (const Frame& f : frames_)
    if (f.name == frame) body = body_index(f.body);
  std::vector<bool> on_path(joints_.size(), false);
  for (int b = body; b > 0;) {
    int carrying = -1;
    for (std::size_t i = 0; i < joints_.size(); ++i)
      if (joint_child_[i] == b) carrying = static_cast<int>(i);
    on_path[carrying] = true;
    b = joint_parent_[carrying];
  }
  Eigen::Matrix<double, 6, Eigen::Dynamic> jac = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, joints.size());
  for (std::size_t c = 0; c < joints.size(); ++c) {
    if (joints[c] < 0 || joints[c] >= dof()) throw InvalidInput("joint index out of range");
    const int ji = movable_[joints[c]];
    if (!on_path[ji]) continue;
    const Joint& j = joints_[ji];
    // The joint frame in the chamber: the child's pose without the joint's own motion.
    const Eigen::Isometry3d chamber_from_joint = poses[joint_parent_[ji]] * j.parent_from_joint;
    const Eigen::Vector3d axis = chamber_from_joint.linear() * j.axis;
    if (j.type == JointType::Prismatic) {
      jac.block<3, 1>(0, c) = axis;
    } else {
      jac.block<3, 1>(0, c) = axis.cross(point - chamber_from_joint.translation()) * kDegToRad;
      jac.block<3, 1>(3, c) = axis * kDegToRad;
    }
  }
  return jac;
}

}  // namespace semtwin
