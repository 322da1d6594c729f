#include "kinematics/inverse_kinematics.hpp"

#include <gtest/gtest.h>

#include <random>

#include "core/error.hpp"

namespace semtwin {
namespace {

const std::string kReference = std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500.json";
const std::vector<std::string> kStage{"stage.x", "stage.y", "stage.z", "stage.rz", "stage.tilt"};

TEST(InverseKinematics, RecoversRandomStageConfigurations) {
  const KinematicTree tree(load_setup(kReference));
  std::mt19937 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    Configuration truth = tree.home();
    for (const std::string& n : kStage) {
      const Joint& j = tree.joint(tree.joint_index(n));
      truth[tree.joint_index(n)] = std::uniform_real_distribution<double>(j.lower, j.upper)(rng);
    }
    truth = tree.quantised(truth);
    const Eigen::Isometry3d target = tree.chamber_from_frame("marker", truth);
    const InverseKinematicsResult r = solve_inverse_kinematics(tree, "marker", target, kStage, tree.home());
    EXPECT_TRUE(r.converged);
    for (const std::string& n : kStage) {
      const int i = tree.joint_index(n);
      EXPECT_NEAR(r.q[i], truth[i], 1e-9) << n << " trial " << trial;
    }
    EXPECT_LT(r.position_error_mm, 1e-9);
  }
}

TEST(InverseKinematics, TargetBeyondTheLimitsEndsOnTheLimit) {
  const KinematicTree tree(load_setup(kReference));
  Eigen::Isometry3d target = tree.chamber_from_frame("marker", tree.home());
  target.translation().x() += 40;  // 27.5 mm of travel would be needed from home; 12.5 mm remain
  const InverseKinematicsResult r = solve_inverse_kinematics(tree, "marker", target, kStage, tree.home());
  EXPECT_NEAR(r.q[tree.joint_index("stage.x")], 25.0, 1e-12);
  EXPECT_NEAR(r.position_error_mm, 27.5, 1e-6);
  ASSERT_FALSE(r.at_limit.empty());
  EXPECT_EQ(r.at_limit.front(), "stage.x");
}

TEST(InverseKinematics, RefusesBadInput) {
  const KinematicTree tree(load_setup(kReference));
  const Eigen::Isometry3d target = tree.chamber_from_frame("marker", tree.home());
  EXPECT_THROW(solve_inverse_kinematics(tree, "marker", target, {}, tree.home()), InvalidInput);
  EXPECT_THROW(solve_inverse_kinematics(tree, "marker", target, {"stage.q"}, tree.home()), InvalidInput);
  Eigen::Isometry3d nan_target = target;
  nan_target.translation().x() = std::nan("");
  EXPECT_THROW(solve_inverse_kinematics(tree, "marker", nan_target, kStage, tree.home()), InvalidInput);
}

}  // namespace
}  // namespace semtwin
