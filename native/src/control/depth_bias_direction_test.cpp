#include "control/depth_bias_direction.hpp"

#include <gtest/gtest.h>

#include <random>

#include "core/error.hpp"

namespace semtwin::control {
namespace {

// x, y, z (mm), tilt (deg). The line of sight's joint change g0; the camera's bias goes along it
// with 1 deg of tilt per mm (as on the benchmark), 40 um at 1 sigma; the steps are good to 5 um
// and 0.05 deg.
const Eigen::Vector4d kSight(0.6, 0.6, 0.5, 0.0);
const Eigen::Vector4d kBias(0.6, 0.6, 0.5, 1.0);

TEST(DepthBiasDirection, LearnsTheTiltThatGoesWithTheDepth) {
  DepthBiasDirection learnt({true, true, true, false}, 0.05 * 0.05);
  EXPECT_EQ(learnt.direction(kSight), kSight);  // nothing learnt yet: the line of sight
  std::mt19937 rng(3);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int k = 0; k < 12; ++k) {
    const Eigen::Vector4d steps(0.005 * normal(rng), 0.005 * normal(rng), 0.005 * normal(rng), 0.05 * normal(rng));
    learnt.add(0.040 * normal(rng) * kBias + steps, kSight);
  }
  EXPECT_EQ(learnt.count(), 12);
  const Eigen::Vector4d g = learnt.direction(kSight);
  EXPECT_NEAR(g[3], 1.0, 0.25);
  EXPECT_LT((g.head<3>() - kSight.head<3>()).norm(), 0.15);
}

// Disagreements without depth (the camera unbiased, the steps off across the sight) teach no
// tilt: the direction stays near the line of sight.
TEST(DepthBiasDirection, NoDepthErrorTeachesNothing) {
  DepthBiasDirection learnt({true, true, true, false}, 0.05 * 0.05);
  const Eigen::Vector4d across(0.6, -0.6, 0.0, 0.1);  // orthogonal to the sight in mm
  for (int k = 0; k < 10; ++k) learnt.add((k % 2 ? 0.01 : -0.01) * across, kSight);
  EXPECT_LT((learnt.direction(kSight) - kSight).norm(), 1e-9);
  learnt.add(Eigen::Vector4d(0, 0, 0, 0.3), Eigen::Vector4d::Zero());  // no line of sight: ignored
  EXPECT_EQ(learnt.count(), 10);
}

// A noise ellipsoid 80 um long along (1, 0, 0) and 3 um across, turned onto (0.6, 0.6, 0.5):
// the long axis follows, the lengths stay, the tilt's variance is kept and its coupling dropped.
TEST(DepthBiasDirection, TurnsTheNoiseOntoTheBiasDirection) {
  DepthBiasDirection learnt({true, true, true, false}, 0.05 * 0.05);
  Eigen::Matrix4d noise = Eigen::Matrix4d::Zero();
  noise.topLeftCorner<3, 3>() = Eigen::Vector3d(0.080 * 0.080, 0.003 * 0.003, 0.003 * 0.003).asDiagonal();
  noise(3, 3) = 0.03 * 0.03;
  noise(0, 3) = noise(3, 0) = 0.5 * 0.080 * 0.03;
  const Eigen::MatrixXd aimed = learnt.aimed_noise(noise, kBias);
  const Eigen::Vector3d along = kBias.head<3>().normalized();
  const Eigen::Vector3d across = Eigen::Vector3d(1, -1, 0).normalized();
  EXPECT_NEAR(along.dot(aimed.block(0, 0, 3, 3) * along), 0.080 * 0.080, 1e-9);
  EXPECT_NEAR(across.dot(aimed.block(0, 0, 3, 3) * across), 0.003 * 0.003, 1e-9);
  EXPECT_NEAR(aimed.block(0, 0, 3, 3).trace(), noise.block(0, 0, 3, 3).trace(), 1e-12);
  EXPECT_EQ(aimed(3, 3), noise(3, 3));
  EXPECT_EQ(aimed(0, 3), 0.0);
  // Already along it: unchanged.
  Eigen::Matrix4d on_axis = Eigen::Matrix4d::Zero();
  on_axis.topLeftCorner<3, 3>() = 0.08 * 0.08 * along * along.transpose() + 1e-5 * Eigen::Matrix3d::Identity();
  on_axis(3, 3) = 1e-3;
  EXPECT_LT((learnt.aimed_noise(on_axis, kBias) - on_axis).norm(), 1e-12);
}

TEST(DepthBiasDirection, RefusesWrongSizes) {
  EXPECT_THROW(DepthBiasDirection({true}, 0), InvalidInput);
  DepthBiasDirection learnt({true, true, true, false}, 0.05 * 0.05);
  EXPECT_THROW(learnt.add(Eigen::Vector3d::Zero(), kSight), InvalidInput);
  EXPECT_THROW(learnt.add(Eigen::Vector4d(NAN, 0, 0, 0), kSight), InvalidInput);
  EXPECT_THROW(learnt.direction(Eigen::Vector3d::Zero()), InvalidInput);
  EXPECT_THROW(learnt.aimed_noise(Eigen::Matrix3d::Identity(), kBias), InvalidInput);
}

}  // namespace
}  // namespace semtwin::control
