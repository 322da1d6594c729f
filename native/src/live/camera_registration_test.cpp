#include "live/camera_registration.hpp"

#include <gtest/gtest.h>

#include <random>

#include "core/error.hpp"
#include "setup/setup.hpp"

namespace semtwin::live {
namespace {

Setup reference_setup() { return load_setup(std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500.json"); }

Eigen::Isometry3d kinematic_camera_from_marker(const Setup& s, const Configuration& q) {
  KinematicTree tree(s);
  return tree.chamber_from_camera(q).inverse() * tree.chamber_from_frame("marker", q);
}

geometry::Pose pose_of(const Eigen::Isometry3d& t) { return {t.linear(), t.translation()}; }

TEST(MeanPose, AveragesTranslationsAndRotationsWhateverTheQuaternionSign) {
  const Eigen::Matrix3d Ra = Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d Rb = Eigen::AngleAxisd(-0.02, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const geometry::Pose mean = mean_pose({{Ra, {1, 2, 3}}, {Rb, {3, 2, 1}}});
  EXPECT_NEAR((mean.R - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
  EXPECT_NEAR((mean.t - Eigen::Vector3d(2, 2, 2)).norm(), 0, 1e-12);
  EXPECT_THROW(mean_pose({}), InvalidInput);
}

// A camera whose real pose differs from the set-up's: frames at home measure the marker where
// that camera sees it; the registered set-up then puts the marker, at every configuration near
// home, where the real camera sees it.
TEST(CameraRegistration, RecoversACameraPoseErrorFromNoisyFramesAtAKnownConfiguration) {
  const semtwin::Setup nominal = reference_setup();
  semtwin::Setup real = nominal;
  Eigen::Isometry3d error = Eigen::Isometry3d::Identity();
  error.linear() = Eigen::AngleAxisd(0.3 * M_PI / 180, Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix();
  error.translation() = Eigen::Vector3d(0.08, -0.05, 0.15);
  real.camera.body_from_camera = nominal.camera.body_from_camera * error;
  KinematicTree tree(nominal);
  const Configuration home = tree.home();

  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.02);  // mm, and about 1 mrad
  std::vector<geometry::Pose> frames;
  for (int i = 0; i < 40; ++i) {
    Eigen::Isometry3d seen = kinematic_camera_from_marker(real, home);
    seen.translation() += Eigen::Vector3d(noise(rng), noise(rng), 3 * noise(rng));
    seen.linear() = seen.linear() * Eigen::AngleAxisd(noise(rng) / 20, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    frames.push_back(pose_of(seen));
  }
  const CameraRegistration reg = register_camera(nominal, home, frames);
  EXPECT_EQ(reg.frames, 40);
  EXPECT_GT(reg.spread_mm.z(), 0.03);
  EXPECT_LT(reg.spread_mm.z(), 0.09);

  Configuration moved = home;
  moved[tree.joint_index("stage.x")] += 0.8;
  moved[tree.joint_index("stage.rz")] += 5.0;
  moved[tree.joint_index("stage.tilt")] += 3.0;
  for (const Configuration& q : {home, moved}) {
    const Eigen::Isometry3d truth = kinematic_camera_from_marker(real, q);
    const Eigen::Isometry3d registered = kinematic_camera_from_marker(reg.setup, q);
    const Eigen::Isometry3d unregistered = kinematic_camera_from_marker(nominal, q);
    EXPECT_LT((registered.translation() - truth.translation()).norm(), 0.02);
    EXPECT_GT((unregistered.translation() - truth.translation()).norm(), 0.1);
    EXPECT_LT(geometry::rotation_angle_deg(registered.linear(), truth.linear()), 0.01);
  }
}

TEST(CameraRegistration, RefusesNoFramesAndJointsOutOfRange) {
  const semtwin::Setup s = reference_setup();
  KinematicTree tree(s);
  Configuration q = tree.home();
  const geometry::Pose seen = pose_of(kinematic_camera_from_marker(s, q));
  EXPECT_THROW(register_camera(s, q, {}), InvalidInput);
  q[tree.joint_index("stage.tilt")] = 80.0;
  EXPECT_THROW(register_camera(s, q, {seen}), InvalidInput);
}

}  // namespace
}  // namespace semtwin::live
