#include "live/camera_registration.hpp"

#include <cmath>

#include "core/error.hpp"

namespace semtwin::live {

geometry::Pose mean_pose(const std::vector<geometry::Pose>& poses) {
  if (poses.empty()) throw InvalidInput("mean_pose: no poses");
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector4d q_sum = Eigen::Vector4d::Zero();
  const Eigen::Quaterniond first(poses.front().R);
  for (const geometry::Pose& p : poses) {
    t += p.t;
    Eigen::Quaterniond q(p.R);
    // q and -q are the same rotation: sum them on one side.
    if (q.dot(first) < 0) q.coeffs() = -q.coeffs();
    q_sum += q.coeffs();
  }
  Eigen::Quaterniond q_mean;
  q_mean.coeffs() = q_sum.normalized();
  return {q_mean.toRotationMatrix(), t / static_cast<double>(poses.size())};
}

CameraRegistration register_camera(const Setup& setup, const Configuration& known,
                                   const std::vector<geometry::Pose>& measured) {
  if (measured.empty()) throw InvalidInput("camera registration: no mapped frames at the known configuration");
  KinematicTree tree(setup);
  const Configuration q = tree.validated(known);
  const Eigen::Isometry3d kinematic = tree.chamber_from_camera(q).inverse() * tree.chamber_from_frame("marker", q);
  const geometry::Pose mean = mean_pose(measured);
  Eigen::Isometry3d measured_mean = Eigen::Isometry3d::Identity();
  measured_mean.linear() = mean.R;
  measured_mean.translation() = mean.t;

  CameraRegistration r;
  r.correction = kinematic * measured_mean.inverse();
  r.offset_mm = kinematic.translation() - mean.t;
  r.rotation_deg = geometry::rotation_angle_deg(Eigen::Matrix3d::Identity(), r.correction.linear());
  Eigen::Vector3d var = Eigen::Vector3d::Zero();
  for (const geometry::Pose& p : measured) var += (p.t - mean.t).cwiseAbs2();
  r.spread_mm = (var / std::max<std::size_t>(1, measured.size() - 1)).cwiseSqrt();
  r.frames = static_cast<int>(measured.size());
  r.setup = setup;
  r.setup.camera.body_from_camera = setup.camera.body_from_camera * r.correction;
  return r;
}

}  // namespace semtwin::live
