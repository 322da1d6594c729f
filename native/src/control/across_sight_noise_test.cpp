#include "control/across_sight_noise.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.hpp"

namespace semtwin::control {
namespace {

// Three translations (mm) and a rotation; the depth runs along (0.6, 0.8, 0) in x, y, and tilts.
const Eigen::Vector4d kDepth(0.6, 0.8, 0.0, 0.5);
const Eigen::Vector4d kAcrossXY(0.8, -0.6, 0.0, 0.0);

// The mapping's claim: 50 um every way on the translations, coupled with nothing; 0.03 deg.
Eigen::Matrix4d claimed() {
  Eigen::Matrix4d c = Eigen::Matrix4d::Zero();
  c.diagonal() << 0.05 * 0.05, 0.05 * 0.05, 0.05 * 0.05, 0.03 * 0.03;
  return c;
}

AcrossSightNoise translations() { return AcrossSightNoise({true, true, true, false}); }

// Disagreements of 3 um across the line of sight (and 80 um along it, which is not counted):
// the scale falls to about (3 / 50)^2, and the claim's part across the line of sight with it,
// while along the line of sight and on the rotation it stays.
TEST(AcrossSightNoise, LearnsThatTheCameraIsBetterAcrossItsLineOfSight) {
  std::mt19937 rng(3);
  std::normal_distribution<double> normal(0.0, 1.0);
  AcrossSightNoise n = translations();
  EXPECT_DOUBLE_EQ(n.scale(), 1.0);
  const Eigen::Vector4d other_across(0, 0, 1, 0);
  for (int i = 0; i < 40; ++i) {
    const Eigen::Vector4d d = 0.080 * normal(rng) * kDepth +
                              0.003 / std::sqrt(2.0) * (normal(rng) * kAcrossXY + normal(rng) * other_across);
    n.add(d, claimed(), kDepth);
  }
  EXPECT_EQ(n.count(), 40);
  EXPECT_GT(std::sqrt(n.scale()), 0.03);
  EXPECT_LT(std::sqrt(n.scale()), 0.1);
  const Eigen::Matrix4d s = n.scaled(claimed(), kDepth);
  const Eigen::Vector3d g = kDepth.head<3>().normalized();
  const Eigen::Vector3d across = kAcrossXY.head<3>();
  EXPECT_NEAR(std::sqrt(g.dot(s.topLeftCorner<3, 3>() * g)), 0.05, 1e-12);
  EXPECT_NEAR(std::sqrt(across.dot(s.topLeftCorner<3, 3>() * across)), 0.05 * std::sqrt(n.scale()), 1e-12);
  EXPECT_NEAR(std::sqrt(s(3, 3)), 0.03, 1e-12);
  EXPECT_TRUE(s.isApprox(s.transpose()));
}

// A camera as bad as claimed keeps the claim; a wild measurement cannot make it count for less
// than the claim; older measurements are forgotten, so the scale follows the estimate's learning.
TEST(AcrossSightNoise, KeepsTheClaimWhenItHoldsAndForgets) {
  AcrossSightNoise n = translations();
  const Eigen::Vector4d wild = 5.0 * kAcrossXY;  // 5 mm across
  n.add(wild, claimed(), kDepth);
  EXPECT_DOUBLE_EQ(n.scale(), 1.0);
  for (int i = 0; i < 100; ++i) n.add(0.0001 * kAcrossXY, claimed(), kDepth);  // 0.1 um
  const double small = n.scale();
  EXPECT_LT(small, 0.01);
  for (int i = 0; i < 100; ++i) n.add(0.050 * std::sqrt(2.0) * kAcrossXY, claimed(), kDepth);  // as claimed
  EXPECT_GT(n.scale(), 0.95);
}

// A depth direction without translations teaches nothing; bad input is refused.
TEST(AcrossSightNoise, IgnoresADirectionWithoutTranslationsAndRefusesBadInput) {
  AcrossSightNoise n = translations();
  n.add(0.001 * kAcrossXY, claimed(), Eigen::Vector4d(0, 0, 0, 1));
  EXPECT_EQ(n.count(), 0);
  EXPECT_TRUE(n.scaled(claimed(), Eigen::Vector4d(0, 0, 0, 1)).isApprox(claimed()));
  EXPECT_THROW(n.add(Eigen::Vector3d::Zero(), claimed(), kDepth), InvalidInput);
  EXPECT_THROW(n.add(Eigen::Vector4d::Constant(NAN), claimed(), kDepth), InvalidInput);
  EXPECT_THROW(n.scaled(Eigen::Matrix3d::Identity(), kDepth), InvalidInput);
  EXPECT_THROW(AcrossSightNoise({true}, 0.0, 0.0), InvalidInput);
  EXPECT_THROW(AcrossSightNoise({true}, 0.0, 2.0, 1.5), InvalidInput);
  EXPECT_THROW(AcrossSightNoise({true}, 0.0, 2.0, 0.9, 0.0), InvalidInput);
  EXPECT_THROW(AcrossSightNoise({true}, -0.001), InvalidInput);
}

// The floor: across the line of sight the scaled covariance never falls below floor_mm, however
// well the disagreements agree; along it and on the rotation nothing is added.
TEST(AcrossSightNoise, AFloorAcrossTheLineOfSightStaysWhateverIsLearnt) {
  AcrossSightNoise n({true, true, true, false}, 0.003);
  for (int i = 0; i < 200; ++i) n.add(0.0001 * kAcrossXY, claimed(), kDepth);  // 0.1 um: learnt down to the ratio's floor
  const Eigen::Matrix4d s = n.scaled(claimed(), kDepth);
  const Eigen::Vector3d g = kDepth.head<3>().normalized();
  const Eigen::Vector3d across = kAcrossXY.head<3>(), other(0, 0, 1);
  const double learnt2 = 0.05 * 0.05 * n.scale();
  EXPECT_NEAR(across.dot(s.topLeftCorner<3, 3>() * across), learnt2 + 0.003 * 0.003, 1e-15);
  EXPECT_NEAR(other.dot(s.topLeftCorner<3, 3>() * other), learnt2 + 0.003 * 0.003, 1e-15);
  EXPECT_NEAR(std::sqrt(g.dot(s.topLeftCorner<3, 3>() * g)), 0.05, 1e-12);
  EXPECT_NEAR(std::sqrt(s(3, 3)), 0.03, 1e-12);
  EXPECT_GT(std::sqrt(across.dot(s.topLeftCorner<3, 3>() * across)), 0.003);
}

}  // namespace
}  // namespace semtwin::control
