#include "control/camera_noise_scale.hpp"

#include <gtest/gtest.h>

#include <random>

#include "core/error.hpp"

namespace semtwin::control {
namespace {

// x, y, z (mm) and tilt (deg); the bias along (0.6, 0.6, 0.5) with 1 deg of tilt per mm.
const Eigen::Vector4d kBias(0.6, 0.6, 0.5, 1.0);

Eigen::Matrix4d isotropic(double sigma_mm, double tilt_deg) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m.topLeftCorner<3, 3>() = sigma_mm * sigma_mm * Eigen::Matrix3d::Identity();
  m(3, 3) = tilt_deg * tilt_deg;
  return m;
}

// The mapping says 30 um; across its bias the camera errs by 4 um and the estimate by 3 um (as
// it believes): the scale comes out near (16 + 9 - 9) / 900, and the scaled noise across g
// is the camera's 4 um, while along g and on the tilt nothing changes.
TEST(CameraNoiseScale, MatchesTheReportedNoiseToTheDisagreements) {
  CameraNoiseScale s({true, true, true, false});
  EXPECT_EQ(s.scale(), 1.0);  // nothing seen yet
  std::mt19937 rng(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Matrix4d R = isotropic(0.030, 0.03), P = isotropic(0.003, 0.05);
  for (int k = 0; k < 400; ++k) {
    const Eigen::Vector4d camera(0.004 * normal(rng), 0.004 * normal(rng), 0.004 * normal(rng), 0);
    const Eigen::Vector4d estimate(0.003 * normal(rng), 0.003 * normal(rng), 0.003 * normal(rng), 0);
    s.observe(camera - estimate + 0.1 * normal(rng) * kBias, R, P, kBias);
  }
  EXPECT_NEAR(s.scale(), 16.0 / 900, 0.004);
  const Eigen::MatrixXd scaled = s.scaled(R, kBias);
  const Eigen::Vector4d along(0.6, 0.6, 0.5, 0);
  const Eigen::Vector4d across(1, -1, 0, 0);
  EXPECT_NEAR(along.normalized().dot(scaled * along.normalized()), 0.030 * 0.030, 1e-12);
  EXPECT_NEAR(std::sqrt(across.normalized().dot(scaled * across.normalized())), 0.004, 0.0015);
  EXPECT_EQ(scaled(3, 3), R(3, 3));
}

// Disagreements as large as the mapping says: no change; never above 1, never below min_scale.
TEST(CameraNoiseScale, StaysWithinItsBounds) {
  CameraNoiseScale s({true, true, true, false}, 0.05, 2);
  const Eigen::Matrix4d R = isotropic(0.010, 0.03), P = isotropic(0.001, 0.05);
  s.observe(Eigen::Vector4d(0.5, -0.5, 0, 0), R, P, kBias);
  EXPECT_EQ(s.scale(), 1.0);  // still warming up
  s.observe(Eigen::Vector4d(0.5, -0.5, 0, 0), R, P, kBias);
  EXPECT_EQ(s.scale(), 1.0);
  CameraNoiseScale t({true, true, true, false}, 0.05, 1);
  t.observe(Eigen::Vector4d::Zero(), R, P, kBias);
  EXPECT_EQ(t.scale(), 0.05);
}

TEST(CameraNoiseScale, RefusesBadInput) {
  EXPECT_THROW(CameraNoiseScale({true}, 0), InvalidInput);
  EXPECT_THROW(CameraNoiseScale({true}, 0.1, 0), InvalidInput);
  CameraNoiseScale s({true, true, true, false});
  EXPECT_THROW(s.observe(Eigen::Vector3d::Zero(), isotropic(1, 1), isotropic(1, 1), kBias), InvalidInput);
  EXPECT_THROW(s.observe(Eigen::Vector4d(NAN, 0, 0, 0), isotropic(1, 1), isotropic(1, 1), kBias), InvalidInput);
  EXPECT_THROW(s.scaled(Eigen::Matrix3d::Identity(), kBias), InvalidInput);
}

}  // namespace
}  // namespace semtwin::control
