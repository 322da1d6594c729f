#include "control/step_camera_estimate.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.hpp"

namespace semtwin::control {
namespace {

// Three joints: x, y (mm) and a rotation (deg, wrapping). The camera's depth runs along x and y
// (g = (0.6, 0.8, 0) mm per mm of depth).
const Eigen::Vector3d kDepth(0.6, 0.8, 0.0);

StepCameraEstimate at_home(double bias_sigma_mm = 0.05) {
  return StepCameraEstimate(Eigen::Vector3d(10, 20, 30), Eigen::Vector3d(1e-6, 1e-6, 1e-4), {false, false, true},
                            bias_sigma_mm);
}

// A camera biased by 60 um along its line of sight, measured 20 times at rest after a move whose
// steps are good to 10 um: the steps keep the depth (the bias is not averaged away as noise
// would be), while an error across the line of sight that the steps made is taken out.
TEST(StepCameraEstimate, TheCamerasDepthBiasDoesNotPullTheSteps) {
  StepCameraEstimate e = at_home();
  e.carry(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(1e-4, 1e-4, 0));  // 10 um each
  const Eigen::Vector3d truth(11 + 0.008 * 0.8, 20 - 0.008 * 0.6, 30);  // 8 um off the steps, across the sight
  const Eigen::Vector3d z = truth + 0.060 * kDepth;
  for (int i = 0; i < 20; ++i) e.fuse(z, Eigen::Vector3d(4e-6, 4e-6, 1e-4), kDepth);
  const Eigen::Vector3d err = e.joints() - truth;
  EXPECT_LT(std::abs(err.dot(kDepth)), 0.060 * 0.05 + 0.001);  // of 60 um, the share 10^2 / (10^2 + 50^2) and noise
  EXPECT_LT(std::abs(err.dot(Eigen::Vector3d(0.8, -0.6, 0))), 0.001);  // across the sight: to the camera's 2 um
  EXPECT_NEAR(e.depth_bias_mm(), 0.060, 0.005);
  // Averaging the camera would have kept all of the bias: 60 um.
}

// Backlash on the rotation (0.1 deg) that the camera sees to 0.01 deg: the camera wins, across
// the wrap at 360 as well.
TEST(StepCameraEstimate, TheCameraTakesOutTheStepsBacklash) {
  StepCameraEstimate e = at_home();
  e.carry(Eigen::Vector3d(0, 0, 330.05), Eigen::Vector3d(0, 0, 0.1 * 0.1));  // counted 360.05, i.e. 0.05
  e.fuse(Eigen::Vector3d(10, 20, 359.95), Eigen::Vector3d(1e-6, 1e-6, 1e-4), kDepth);
  EXPECT_NEAR(std::remainder(e.joints()[2] - 359.95, 360.0), 0.0, 0.002);
  EXPECT_LT(e.sigma()[2], 0.011);
}

// A restart takes the measurement at the sigmas given; the same measurement again then changes
// nothing. At a new set-point the bias is less known.
TEST(StepCameraEstimate, ARestartTakesTheMeasurement) {
  StepCameraEstimate e = at_home();
  const Eigen::Vector3d z(11, 21, 31);
  e.restart(z, Eigen::Vector3d(0.04, 0.04, 0.2));
  EXPECT_EQ(e.joints(), z);
  EXPECT_NEAR(e.sigma()[0], 0.04, 1e-12);
  EXPECT_NEAR(e.depth_bias_sigma_mm(), 0.05, 1e-12);
  e.fuse(z, Eigen::Vector3d(1e-6, 1e-6, 1e-4), kDepth);
  EXPECT_LT((e.joints() - z).norm(), 1e-12);
  EXPECT_LT(e.sigma()[0], 0.04);
  const double before = e.depth_bias_sigma_mm();
  e.let_depth_bias_change();
  EXPECT_GT(e.depth_bias_sigma_mm(), before);
}

TEST(StepCameraEstimate, RefusesWrongSizesAndBadSigmas) {
  EXPECT_THROW(StepCameraEstimate(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), {false, false}, 0.05), InvalidInput);
  EXPECT_THROW(StepCameraEstimate(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), {false, false, false}, 0), InvalidInput);
  StepCameraEstimate e = at_home();
  EXPECT_THROW(e.fuse(Eigen::Vector2d::Zero(), Eigen::Vector3d::Ones(), kDepth), InvalidInput);
  EXPECT_THROW(e.carry(Eigen::Vector3d(NAN, 0, 0), Eigen::Vector3d::Zero()), InvalidInput);
  EXPECT_THROW(e.fuse(Eigen::Vector3d(10, 20, 30), Eigen::Vector3d(1e-6, 0, 1e-4), kDepth), InvalidInput);
  EXPECT_EQ(e.joints(), Eigen::Vector3d(10, 20, 30));  // a refused input leaves it as it was
}

}  // namespace
}  // namespace semtwin::control
