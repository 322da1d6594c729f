#include "mapping/jump_gate.hpp"

#include <gtest/gtest.h>

namespace semtwin::mapping {
namespace {

Eigen::Isometry3d at_x(double x_mm, double rz_deg = 0) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(x_mm, 0, 0);
  t.linear() = Eigen::AngleAxisd(rz_deg * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return t;
}

const JumpLimits kLimits{3.0, 10.0, 2};

TEST(JumpGate, PassesSmallMovesAndTheFirstFrame) {
  JumpGate gate;
  const JumpGate::Verdict small = gate.check(at_x(0), at_x(1), true, kLimits);
  EXPECT_TRUE(small.accepted);
  EXPECT_NEAR(small.jump_mm, 1.0, 1e-12);
  EXPECT_TRUE(gate.check(at_x(0), at_x(20), false, kLimits).accepted);  // nothing measured yet
}

TEST(JumpGate, HoldsAJumpUntilTheNextFramesAgreeOnIt) {
  JumpGate gate;
  const JumpGate::Verdict first = gate.check(at_x(0), at_x(5), true, kLimits);
  EXPECT_FALSE(first.accepted);
  EXPECT_NEAR(first.jump_mm, 5.0, 1e-12);
  EXPECT_FALSE(gate.check(at_x(0), at_x(0, 15), true, kLimits).accepted);  // a turn elsewhere: starts over
  EXPECT_FALSE(gate.check(at_x(0), at_x(5), true, kLimits).accepted);      // back to 5 mm: one vote again
  EXPECT_TRUE(gate.check(at_x(0), at_x(5.5), true, kLimits).accepted);     // within a third of the limit
  EXPECT_FALSE(gate.check(at_x(5), at_x(10), true, kLimits).accepted);     // accepted: the votes began again
}

}  // namespace
}  // namespace semtwin::mapping
