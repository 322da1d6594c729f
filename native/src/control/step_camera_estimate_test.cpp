#include "control/step_camera_estimate.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.hpp"

namespace semtwin::control {
namespace {

// Three joints: x, y (mm) and a rotation (deg, wrapping). The camera's depth runs along x and y
// (g = (0.6, 0.8, 0) mm per mm of depth).
const Eigen::Vector3d kDepth(0.6, 0.8, 0.0);
const Eigen::Vector3d kAcross(0.8, -0.6, 0.0);

// Lead screws: 1 % pitch error, 10 um of backlash (5 um each side of the dead band), a drift of
// up to 0.25 um/s; the rotation 0.1 deg of backlash.
std::vector<DriveErrorModel> steppers() {
  DriveErrorModel linear;
  linear.travel_error = 0.01;
  linear.reversal = 0.005;
  linear.reversal_sigma = 0.0025;
  linear.drift_per_s = 2.5e-4;
  DriveErrorModel rotary = linear;
  rotary.reversal = 0.05;
  rotary.reversal_sigma = 0.025;
  rotary.drift_per_s = 5e-4;
  return {linear, linear, rotary};
}

// A camera's noise at rest: 2 um across its line of sight, 14 um along it, 0.01 deg on the rotation.
Eigen::Matrix3d camera_noise() {
  Eigen::Matrix3d c = 0.002 * 0.002 * kAcross * kAcross.transpose() + 0.014 * 0.014 * kDepth * kDepth.transpose();
  c(2, 2) = 1e-4;
  return c;
}

// Where in its 10 um dead band a carriage starts is not known: uniform, 1 sigma 5 / sqrt(3) um.
const double kStartPlay = 0.005 / std::sqrt(3.0);

StepCameraEstimate at_home(double bias_sigma_mm = 0.05) {
  return StepCameraEstimate(Eigen::Vector3d(10, 20, 30), Eigen::Vector3d(1e-6, 1e-6, 1e-4), {false, false, true},
                            steppers(), bias_sigma_mm);
}

// A camera biased by 60 um along its line of sight, measured 20 times at rest after a move whose
// steps are good to 10 um: the steps keep the depth (the bias is not averaged away as noise
// would be), while an error across the line of sight that the steps made is taken out.
TEST(StepCameraEstimate, TheCamerasDepthBiasDoesNotPullTheSteps) {
  StepCameraEstimate e = at_home();
  e.carry(Eigen::Vector3d(1, 0, 0));                                    // 10 um of pitch error at 1 sigma
  const Eigen::Vector3d truth = Eigen::Vector3d(11, 20, 30) + 0.008 * kAcross;  // 8 um off, across the sight
  const Eigen::Vector3d z = truth + 0.060 * kDepth;
  for (int i = 0; i < 20; ++i) e.fuse(z, camera_noise(), kDepth);
  const Eigen::Vector3d err = e.joints() - truth;
  // Along the sight the steps' own error is unknown to the camera (10 um at 1 sigma, 6 of them
  // along the sight), and of the 60 um bias at most the share 10^2 / (10^2 + 50^2) goes in.
  EXPECT_LT(std::abs(err.dot(kDepth)), 0.006);
  EXPECT_LT(std::abs(err.dot(kAcross)), 0.001);  // across the sight: to the camera's 2 um
  EXPECT_NEAR(e.depth_bias_mm(), 0.060, 0.007);
  // Averaging the camera would have kept all of the bias: 60 um.
}

// Backlash on the rotation (0.1 deg) that the camera sees to 0.01 deg: the camera wins, across
// the wrap at 360 as well, and the reversal is learnt.
TEST(StepCameraEstimate, TheCameraTakesOutTheStepsBacklash) {
  StepCameraEstimate e = at_home();
  e.carry(Eigen::Vector3d(0, 0, 330.05));  // counted 360.05, i.e. 0.05
  e.fuse(Eigen::Vector3d(10, 20, 359.95), Eigen::Vector3d(1e-6, 1e-6, 1e-4).asDiagonal(), kDepth);
  EXPECT_NEAR(std::remainder(e.joints()[2] - 359.95, 360.0), 0.0, 0.002);
  EXPECT_LT(e.sigma()[2], 0.011);
}

// Out and back fifty times, no camera: a lead screw's error does not add up. Its pitch cancels
// on the way back and the backlash is a dead band, so the joint's 1 sigma stays that of one
// reversal and the pitch over 1 mm (a random walk of each move's error would give 7 times that).
TEST(StepCameraEstimate, OutAndBackDoesNotAddUp) {
  StepCameraEstimate e = at_home();
  for (int i = 0; i < 50; ++i) {
    e.carry(Eigen::Vector3d(1, 0, 0));
    e.carry(Eigen::Vector3d(-1, 0, 0));
  }
  EXPECT_NEAR(e.joints()[0], 10.005, 1e-12);  // the carriage on the far side of its dead band
  EXPECT_LT(e.sigma()[0], 0.0051);
  e.carry(Eigen::Vector3d(1, 0, 0));
  EXPECT_NEAR(e.joints()[0], 10.995, 1e-12);
  EXPECT_NEAR(e.sigma()[0], std::sqrt(0.001 * 0.001 + 0.010 * 0.010 + 0.0025 * 0.0025), 1e-6);
}

// A short move back (less than the dead band) leaves the carriage where it was; a longer one
// moves it by what is left once the band is crossed. A fixed reversal error (q = c + r s) would
// have said the first moved the joint 6 um forwards.
TEST(StepCameraEstimate, AShortReversalStaysInTheDeadBand) {
  StepCameraEstimate e = at_home();
  e.carry(Eigen::Vector3d(0.5, 0, 0));
  const double there = e.joints()[0];
  EXPECT_NEAR(there, 10.495, 1e-12);
  e.carry(Eigen::Vector3d(-0.004, 0, 0));
  EXPECT_NEAR(e.joints()[0], there, 1e-12);
  EXPECT_NEAR(e.play()[0], -0.001, 1e-12);
  e.carry(Eigen::Vector3d(-0.011, 0, 0));  // 6 um left of the band to cross, then 5 um of motion
  EXPECT_NEAR(e.joints()[0], there - 0.005, 1e-12);
  EXPECT_NEAR(e.play()[0], 0.005, 1e-12);
  e.carry(Eigen::Vector3d(0.003, 0, 0));
  EXPECT_NEAR(e.joints()[0], there - 0.005, 1e-12);
  // To go 2 um forwards from here (the carriage 2 um ahead of the motor) the motor first takes up 7 um.
  const Eigen::Vector3d t = e.travel_for(Eigen::Vector3d(0.002, -0.001, 0));
  EXPECT_NEAR(t[0], 0.007 + 0.002, 1e-12);
  EXPECT_NEAR(t[1], -0.005 - 0.001, 1e-12);  // y starts in the middle of its band
  EXPECT_EQ(t[2], 0.0);
  e.carry(t);
  EXPECT_NEAR(e.joints()[0], there - 0.003, 1e-12);
}

// Corrections after each set-point that mostly stay inside the dead band, the camera precise
// across its line of sight: the half-band and the pitch are learnt all the same, and the last
// set-points end within 2 um.
TEST(StepCameraEstimate, LearnsTheDeadBandFromShortCorrections) {
  std::mt19937 rng(11);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> within(-1.0, 1.0);
  const double pitch = 0.007, half_band = 0.006;
  const Eigen::Vector3d home(10, 20, 30);
  StepCameraEstimate e = at_home();
  double motor = 10, carriage = 10;  // x: the motor's counted place and the carriage's true one
  const auto move = [&](double t) {
    e.carry(Eigen::Vector3d(t, 0, 0));
    motor += t;
    const double m = 10 + (1 + pitch) * (motor - 10);  // where the screw puts a carriage in contact
    carriage = std::min(std::max(carriage, m - half_band), m + half_band);
  };
  double worst = 0;
  for (int set_point = 0; set_point < 40; ++set_point) {
    move(10 + within(rng) - e.joints()[0]);
    e.let_depth_bias_change();
    const double bias = 0.030 * normal(rng);
    for (int correction = 0; correction < 3; ++correction) {
      const Eigen::Vector3d truth(carriage, 20, 30);
      const Eigen::Vector3d z = truth + (bias + 0.014 * normal(rng)) * kDepth + 0.002 * normal(rng) * kAcross;
      e.fuse(z, camera_noise(), kDepth);
      move(0.004 * within(rng));
    }
    const Eigen::Vector3d truth(carriage, 20, 30);
    e.fuse(truth + bias * kDepth + 0.002 * normal(rng) * kAcross, camera_noise(), kDepth);
    if (set_point >= 20) worst = std::max(worst, std::abs(e.joints()[0] - carriage));
  }
  EXPECT_LT(worst, 0.002);
  EXPECT_NEAR(e.reversal()[0], half_band, 0.001);
  EXPECT_NEAR(e.travel_error_forward()[0], pitch, 0.001);
}

// The offsets drift at a constant rate: their sigma grows in proportion to the time.
TEST(StepCameraEstimate, TheOffsetDriftsWithTime) {
  StepCameraEstimate e = at_home();
  e.advance_to(100);
  const double sigma = std::sqrt(0.001 * 0.001 + kStartPlay * kStartPlay + 2.5e-4 * 100 * 2.5e-4 * 100);
  EXPECT_NEAR(e.sigma()[0], sigma, 1e-6);
  e.advance_to(50);  // the clock does not go back
  EXPECT_NEAR(e.sigma()[0], sigma, 1e-6);
}

// A simulated lead-screw stage (pitch errors of +0.8 % and -0.9 %, backlash of 9 and 11 um)
// driven to 40 random set-points within a millimetre, measured by a camera whose depth bias
// changes from pose to pose (30 um at 1 sigma, as the mapping's), its noise as camera_noise().
// The camera across its line of sight teaches the drives' errors, and they then carry the depth:
// the last 20 set-points end within 4 um of the truth (the camera alone: 30 um along the sight),
// and the pitch and backlash are learnt.
TEST(StepCameraEstimate, LearnsTheDrivesErrorsAcrossTheSightAndKeepsTheDepth) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> within(-1.0, 1.0);
  const Eigen::Vector2d pitch(0.008, -0.009), half_backlash(0.0045, 0.0055);
  const Eigen::Vector3d home(10, 20, 30);
  StepCameraEstimate e = at_home();
  Eigen::Vector3d counted = home, truth = home;
  Eigen::Vector2d side = Eigen::Vector2d::Zero();  // where each carriage sits in its dead band
  double worst = 0;
  for (int set_point = 0; set_point < 40; ++set_point) {
    const Eigen::Vector3d goal(home[0] + within(rng), home[1] + within(rng), 30);
    const Eigen::Vector3d travel = goal - e.joints();
    e.carry(travel);
    counted += travel;
    for (int k = 0; k < 2; ++k) {
      if (travel[k] != 0) side[k] = travel[k] > 0 ? -1 : 1;
      truth[k] = home[k] + (1 + pitch[k]) * (counted[k] - home[k]) + side[k] * half_backlash[k];
    }
    e.let_depth_bias_change();
    const double bias = 0.030 * normal(rng);
    for (int frame = 0; frame < 3; ++frame) {
      const Eigen::Vector3d z = truth + (bias + 0.014 * normal(rng)) * kDepth + 0.002 * normal(rng) * kAcross;
      e.fuse(z, camera_noise(), kDepth);
    }
    if (set_point >= 20) worst = std::max(worst, (e.joints() - truth).head<2>().norm());
  }
  EXPECT_LT(worst, 0.004);
  EXPECT_NEAR(e.travel_error_forward()[0], pitch[0], 0.0015);
  EXPECT_NEAR(e.travel_error_backward()[1], pitch[1], 0.0015);
  EXPECT_NEAR(e.reversal()[0], half_backlash[0], 0.001);
  EXPECT_NEAR(e.reversal()[1], half_backlash[1], 0.001);
}

// A planar marker's depth is read with its tilt: g has a rotation too (0.5 deg per mm here), and
// the camera's rotations, precise, say what b is. Its translations also read 40 um deeper than
// that at every pose (where it was registered they read true): a persistent offset m, learnt,
// that must not go into the joints along the line of sight.
TEST(StepCameraEstimate, TheTranslationsDepthOffsetIsLearntNotTakenForTheJoints) {
  std::mt19937 rng(11);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> within(-1.0, 1.0);
  const Eigen::Vector3d g(0.6, 0.8, 0.5), translations(0.6, 0.8, 0.0);
  const double offset = 0.040;
  Eigen::Matrix3d noise = 0.002 * 0.002 * kAcross * kAcross.transpose() + 0.014 * 0.014 * kDepth * kDepth.transpose();
  noise(2, 2) = 0.005 * 0.005;
  const Eigen::Vector3d home(10, 20, 30);
  StepCameraEstimate e = at_home();
  Eigen::Vector3d truth = home;
  double along = 0;
  for (int set_point = 0; set_point < 40; ++set_point) {
    const Eigen::Vector3d goal(home[0] + within(rng), home[1] + within(rng), 30 + within(rng));
    const Eigen::Vector3d travel = goal - e.joints();
    e.advance_to(1.2 * (set_point + 1));  // a set-point a second or so: the drift's uncertainty grows
    e.carry(travel);
    truth += travel;  // the drives true and steady: only the camera's errors are in play
    e.let_depth_bias_change();
    const double bias = 0.050 * normal(rng);
    const Eigen::Vector3d z = truth + bias * g + offset * translations + 0.002 * normal(rng) * kAcross;
    e.fuse(z, noise, g, Eigen::VectorXd(translations));
    along = (e.joints() - truth).head<2>().dot(kDepth.head<2>());
  }
  EXPECT_LT(std::abs(along), 0.003);
  EXPECT_NEAR(e.depth_offset_mm(), offset, 0.01);
}

// A restart takes the measurement at the sigmas given; the same measurement again then changes
// nothing. At a new set-point the bias is less known.
TEST(StepCameraEstimate, ARestartTakesTheMeasurement) {
  StepCameraEstimate e = at_home();
  const Eigen::Vector3d z(11, 21, 31);
  e.restart(z, Eigen::Vector3d(0.04, 0.04, 0.2));
  EXPECT_LT((e.joints() - z).norm(), 1e-12);
  EXPECT_NEAR(e.sigma()[0], std::hypot(0.04, kStartPlay), 1e-12);  // the dead band's play is still unknown
  EXPECT_NEAR(e.depth_bias_sigma_mm(), 0.05, 1e-12);
  e.fuse(z, Eigen::Vector3d(1e-6, 1e-6, 1e-4).asDiagonal(), kDepth);
  EXPECT_LT((e.joints() - z).norm(), 1e-12);
  EXPECT_LT(e.sigma()[0], 0.04);
  const double before = e.depth_bias_sigma_mm();
  e.let_depth_bias_change();
  EXPECT_GT(e.depth_bias_sigma_mm(), before);
}

TEST(StepCameraEstimate, RefusesWrongSizesAndBadSigmas) {
  EXPECT_THROW(StepCameraEstimate(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), {false, false}, steppers(), 0.05),
               InvalidInput);
  EXPECT_THROW(StepCameraEstimate(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), {false, false, false}, steppers(), 0),
               InvalidInput);
  std::vector<DriveErrorModel> bad = steppers();
  bad[1].reversal = -1;
  EXPECT_THROW(StepCameraEstimate(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), {false, false, false}, bad, 0.05),
               InvalidInput);
  StepCameraEstimate e = at_home();
  EXPECT_THROW(e.fuse(Eigen::Vector2d::Zero(), camera_noise(), kDepth), InvalidInput);
  EXPECT_THROW(e.carry(Eigen::Vector3d(NAN, 0, 0)), InvalidInput);
  EXPECT_THROW(e.fuse(Eigen::Vector3d(10, 20, 30), Eigen::Vector3d(1e-6, 0, 1e-4).asDiagonal(), kDepth), InvalidInput);
  EXPECT_THROW(e.advance_to(INFINITY), InvalidInput);
  Eigen::Matrix3d lopsided = camera_noise();
  lopsided(0, 1) += 1e-3;
  EXPECT_THROW(e.fuse(Eigen::Vector3d(10, 20, 30), lopsided, kDepth), InvalidInput);
  EXPECT_THROW(e.fuse(Eigen::Vector3d(10, 20, 30), Eigen::Matrix2d::Identity(), kDepth), InvalidInput);
  EXPECT_EQ(e.joints(), Eigen::Vector3d(10, 20, 30));  // a refused input leaves it as it was
}

}  // namespace
}  // namespace semtwin::control
