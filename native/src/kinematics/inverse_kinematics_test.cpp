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

TEST(InverseKinematics, OnTheStepGridTheFineJointsTakeUpTheCoarseJointsRounding) {
  // A marker pose between the tilt's 0.5 deg steps: rounding each joint alone leaves the tilt's
  // rounding at the marker; snapping the tilt first and solving x, y, z again leaves only what the
  // translations cannot make up, and the result is still on every joint's grid.
  const KinematicTree tree(load_setup(kReference));
  std::mt19937 rng(5);
  double snapped_sum = 0, rounded_sum = 0;
  for (int trial = 0; trial < 20; ++trial) {
    Configuration q = tree.home();
    for (const std::string& n : kStage) {
      const Joint& j = tree.joint(tree.joint_index(n));
      const double middle = 0.5 * (j.lower + j.upper), reach = j.wraps ? 180.0 : 0.3 * (j.upper - j.lower);
      q[tree.joint_index(n)] = std::uniform_real_distribution<double>(middle - reach, middle + reach)(rng);
    }
    const Eigen::Isometry3d target = tree.chamber_from_frame("marker", q);
    InverseKinematicsOptions continuous;
    continuous.quantise = false;
    const InverseKinematicsResult exact = solve_inverse_kinematics(tree, "marker", target, kStage, tree.home(), continuous);
    const InverseKinematicsResult snapped = solve_inverse_kinematics(tree, "marker", target, kStage, tree.home());
    const Configuration rounded = tree.quantised(exact.q);
    const double rounded_mm = (tree.chamber_from_frame("marker", rounded).translation() - target.translation()).norm();
    EXPECT_LE(snapped.position_error_mm, rounded_mm + 1e-9) << "trial " << trial;
    snapped_sum += snapped.position_error_mm;
    rounded_sum += rounded_mm;
    EXPECT_EQ(tree.quantised(snapped.q), snapped.q) << "trial " << trial;
  }
  EXPECT_LT(snapped_sum, 0.6 * rounded_sum);  // measured: 0.45 of it (4.4 um a trial against 9.8)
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
