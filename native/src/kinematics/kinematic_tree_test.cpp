#include "kinematics/kinematic_tree.hpp"

#include <gtest/gtest.h>

#include <random>

#include "core/error.hpp"

namespace semtwin {
namespace {

const std::string kReference = std::string(SEMTWIN_SOURCE_DIR) + "/scenes/hitachi_s4500.json";

// A two-joint chain small enough to work out by hand: a revolute joint about z at (10, 0, 0)
// carrying an arm, a prismatic joint along the arm's x at (5, 0, 0) carrying a slider.
Setup hand_checked_setup() {
  return parse_setup(R"({
    "name": "hand", "bodies": [{"name": "chamber"}, {"name": "arm"}, {"name": "slider"}],
    "joints": [
      {"name": "arm.turn", "type": "revolute", "parent": "chamber", "child": "arm", "axis": [0, 0, 2],
       "origin": {"xyz": [10, 0, 0]}, "limits": [-90, 90], "step": 0.5, "home": 0},
      {"name": "arm.slide", "type": "prismatic", "parent": "arm", "child": "slider", "axis": [1, 0, 0],
       "origin": {"xyz": [5, 0, 0]}, "limits": [0, 3], "step": 0.001, "home": 1}],
    "frames": [{"name": "slider.tip", "body": "slider", "origin": {"xyz": [1, 0, 0]}}],
    "camera": {"body": "chamber", "pose": {"eye": [0, 0, 50], "target": [0, 0, 0], "up": [0, 1, 0]},
               "resolution": [100, 80], "focal_length_mm": 5, "pixel_pitch_mm": 0.01, "frame_rate_hz": 25},
    "marker": {"body": "slider", "plate": [4, 4, 1], "cubes": {"rows": 1, "cols": 1, "size": 1}}
  })");
}

TEST(KinematicTree, ForwardMatchesHandComputation) {
  const KinematicTree tree(hand_checked_setup());
  ASSERT_EQ(tree.dof(), 2);
  const Configuration q = tree.with(tree.home(), {{"arm.turn", 90}, {"arm.slide", 2}});
  // Turned 90 degrees about z at (10, 0, 0): the arm's x is the chamber's y.
  const Eigen::Vector3d tip = tree.chamber_from_frame("slider.tip", q).translation();
  EXPECT_NEAR((tip - Eigen::Vector3d(10, 5 + 2 + 1, 0)).norm(), 0, 1e-12);
  const Eigen::Matrix3d r = tree.chamber_from_body("slider", q).linear();
  EXPECT_NEAR((r.col(0) - Eigen::Vector3d(0, 1, 0)).norm(), 0, 1e-12);
}

TEST(KinematicTree, LimitsAreRefusedWithTheirName) {
  const KinematicTree tree(load_setup(kReference));
  const Configuration home = tree.home();
  EXPECT_NO_THROW(tree.check_limits(home));
  try {
    tree.check_limits(tree.with(home, {{"stage.x", 25.5}}));
    FAIL() << "out-of-range stage.x accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("joint 'stage.x': 25.5 mm is outside its limits [0, 25] mm"),
              std::string::npos) << e.what();
  }
  EXPECT_THROW(tree.check_limits(tree.with(home, {{"stage.tilt", -5.5}})), InvalidInput);
  EXPECT_THROW(tree.check_limits(tree.with(home, {{"left.c", std::nan("")}})), InvalidInput);
  EXPECT_THROW(tree.with(home, {{"stage.w", 1}}), InvalidInput);
  EXPECT_NO_THROW(tree.check_limits(tree.with(home, {{"stage.rz", 725}})));  // a full-turn joint wraps
}

TEST(KinematicTree, QuantisationSnapsToSteps) {
  const KinematicTree tree(load_setup(kReference));
  const Configuration q = tree.quantised(tree.with(
      tree.home(), {{"stage.x", 12.5009}, {"stage.z", 3.011}, {"stage.rz", 360.1}, {"stage.tilt", 44.9}, {"left.c", 1.00000013}}));
  EXPECT_NEAR(q[tree.joint_index("stage.x")], 12.500, 1e-12);
  EXPECT_NEAR(q[tree.joint_index("stage.z")], 3.02, 1e-12);
  EXPECT_NEAR(q[tree.joint_index("stage.rz")], 0.18, 1e-12);
  EXPECT_NEAR(q[tree.joint_index("stage.tilt")], 45.0, 1e-12);
  EXPECT_NEAR(q[tree.joint_index("left.c")], 1.00000025, 1e-15);
  const Configuration wrapped = tree.quantised(tree.with(tree.home(), {{"stage.rz", 359.95}}));
  EXPECT_NEAR(wrapped[tree.joint_index("stage.rz")], 0.0, 1e-12);
}

TEST(KinematicTree, JacobianMatchesFiniteDifferences) {
  const KinematicTree tree(load_setup(kReference));
  std::mt19937 rng(7);
  std::vector<int> all;
  for (int i = 0; i < tree.dof(); ++i) all.push_back(i);
  for (const char* frame : {"marker", "left.tip", "right.tip"}) {
    Configuration q = tree.home();
    for (int i = 0; i < tree.dof(); ++i) {
      const Joint& j = tree.joint(i);
      q[i] = std::uniform_real_distribution<double>(j.lower + 1, j.upper - 1)(rng);
    }
    const auto jac = tree.frame_jacobian(frame, q, all);
    const Eigen::Isometry3d p0 = tree.chamber_from_frame(frame, q);
    for (int i = 0; i < tree.dof(); ++i) {
      const double h = 1e-6;
      Configuration dq = q;
      dq[i] += h;
      const Eigen::Isometry3d p1 = tree.chamber_from_frame(frame, dq);
      const Eigen::Vector3d v = (p1.translation() - p0.translation()) / h;
      const Eigen::AngleAxisd w(p1.linear() * p0.linear().transpose());
      EXPECT_LT((jac.block<3, 1>(0, i) - v).norm(), 1e-5) << frame << " " << tree.joint(i).name;
      EXPECT_LT((jac.block<3, 1>(3, i) - w.axis() * w.angle() / h).norm(), 1e-6) << frame << " " << tree.joint(i).name;
    }
  }
}

TEST(KinematicTree, ProbeTipsSitAboveTheMarkerAtHome) {
  const KinematicTree tree(load_setup(kReference));
  const Eigen::Vector3d marker = tree.chamber_from_frame("marker", tree.home()).translation();
  for (const char* tip : {"left.tip", "right.tip"}) {
    const Eigen::Vector3d d = tree.chamber_from_frame(tip, tree.home()).translation() - marker;
    EXPECT_NEAR(d.z(), 2.0, 1e-9) << tip;  // 1 mm above the cubes (1 mm high)
    EXPECT_NEAR(std::abs(d.y()), 2.0, 1e-9) << tip;
  }
  EXPECT_NEAR(marker.z(), -15.0, 1e-12);  // stage.z is the working distance below the pole piece
}

TEST(KinematicTree, JointsMovingAFrame) {
  const KinematicTree tree(load_setup(kReference));
  EXPECT_EQ(tree.joints_moving("marker"),
            (std::vector<std::string>{"stage.z", "stage.tilt", "stage.y", "stage.x", "stage.rz"}));
  EXPECT_EQ(tree.joints_moving("left.tip"),
            (std::vector<std::string>{"stage.z", "stage.tilt", "stage.y", "stage.x", "left.a", "left.b", "left.c"}));
  EXPECT_THROW(tree.joints_moving("nowhere"), InvalidInput);
}

}  // namespace
}  // namespace semtwin
