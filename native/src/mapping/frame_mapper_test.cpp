#include "mapping/frame_mapper.hpp"

#include <gtest/gtest.h>

#include "mapping/test_drawing.hpp"

namespace semtwin::mapping {
namespace {

using Rig = testing::DrawnRig;

TEST(ReferenceMap, FeaturesLieOnTheMarkerWithExact3D) {
  const Rig rig;
  const ReferenceMap map = rig.map_at(rig.tree.home());
  EXPECT_GT(map.points.size(), 10u);
  EXPECT_EQ(map.points.size(), map.features.features.size());
  for (const MapPoint& p : map.points) {  // on a face of one of the boxes
    bool on_a_face = false;
    for (const MarkerBox& b : rig.marker.boxes()) {
      const bool inside = (p.marker_xyz.array() >= b.lower.array() - 1e-9).all() &&
                          (p.marker_xyz.array() <= b.upper.array() + 1e-9).all();
      const double to_face = std::min((p.marker_xyz - b.lower).cwiseAbs().minCoeff(),
                                      (p.marker_xyz - b.upper).cwiseAbs().minCoeff());
      on_a_face = on_a_face || (inside && to_face < 1e-9);
    }
    EXPECT_TRUE(on_a_face) << p.marker_xyz.transpose();
  }
}

TEST(FrameMapper, RecoversAStageMoveFromANoisyFrame) {
  const Rig rig;
  const Configuration home = rig.tree.home();
  FrameMapper mapper(rig.setup, rig.map_at(home), home);
  const Configuration truth = rig.at({{"stage.x", 13.0}, {"stage.y", 12.2}, {"stage.rz", 4.5}});
  const FrameResult r = mapper.process(testing::to_gray(rig.picture(truth, 3.0).image));
  ASSERT_NE(r.status, FrameStatus::lost) << r.message;
  // One pass against a map seen from elsewhere: depth along the line of sight is the weak direction
  // of a 10 mm marker at 100 mm (the render loop takes it further, see render_loop_test).
  for (const char* j : {"stage.x", "stage.y", "stage.z"})
    EXPECT_NEAR(r.joints[rig.tree.joint_index(j)], truth[rig.tree.joint_index(j)], 0.25) << j;
  EXPECT_NEAR(r.joints[rig.tree.joint_index("stage.rz")], 4.5, 0.9);
  EXPECT_LT(r.reprojection_px, 0.5);
  EXPECT_GE(r.inliers, 8);
}

TEST(FrameMapper, BadFramesAreLostAndLeaveTheStateAlone) {
  const Rig rig;
  const Configuration home = rig.tree.home();
  FrameMapper mapper(rig.setup, rig.map_at(home), home);
  const Configuration before = mapper.configuration();

  FrameResult r = mapper.process(GrayImage(rig.setup.camera.width, rig.setup.camera.height, 0.0f));
  EXPECT_EQ(r.status, FrameStatus::lost);
  EXPECT_NE(r.message.find("no features"), std::string::npos) << r.message;

  r = mapper.process(GrayImage(320, 240, 100.0f));
  EXPECT_EQ(r.status, FrameStatus::lost);
  EXPECT_NE(r.message.find("the camera gives 604x576"), std::string::npos) << r.message;

  // The marker out of view: only the background's texture.
  const Configuration away = rig.at({{"stage.x", 25.0}, {"stage.y", 25.0}});
  testing::Drawing empty = rig.picture(away, 2.0);
  r = mapper.process(testing::to_gray(empty.image));
  (void)r;  // at 17 mm off it may or may not be seen; what matters is below
  EXPECT_EQ(mapper.configuration().size(), before.size());

  mapper.reset(home);
  cv::Mat texture = rig.picture(home, 0.0).image;
  texture.setTo(70.0f, rig.picture(home, 0.0).mask);  // paint the marker out
  r = mapper.process(testing::to_gray(texture));
  EXPECT_EQ(r.status, FrameStatus::lost);
  EXPECT_TRUE(mapper.configuration().isApprox(before));
}

TEST(FrameMapper, ASuddenJumpWaitsForConfirmation) {
  const Rig rig;
  const Configuration home = rig.tree.home();
  FrameMapper mapper(rig.setup, rig.map_at(home), home);
  ASSERT_NE(mapper.process(testing::to_gray(rig.picture(home, 2.0, 1).image)).status, FrameStatus::lost);
  const Configuration far = rig.at({{"stage.x", 8.0}});
  FrameResult r = mapper.process(testing::to_gray(rig.picture(far, 2.0, 2).image));
  EXPECT_EQ(r.status, FrameStatus::lost);
  EXPECT_NEAR(mapper.configuration()[rig.tree.joint_index("stage.x")], 12.5, 0.1);
  bool told = r.message.find("sudden jump") != std::string::npos;
  for (unsigned seed = 3; seed < 6 && r.status == FrameStatus::lost; ++seed) {
    r = mapper.process(testing::to_gray(rig.picture(far, 2.0, seed).image));
    told = told || r.message.find("sudden jump") != std::string::npos;
  }
  EXPECT_TRUE(told);
  ASSERT_NE(r.status, FrameStatus::lost) << r.message;
  EXPECT_NEAR(r.joints[rig.tree.joint_index("stage.x")], 8.0, 0.15);
}

// The state is all a frame changes: restored, the same frame maps to the same result.
TEST(FrameMapper, RestoredStateMapsAFrameAgainAlike) {
  const Rig rig;
  const Configuration home = rig.tree.home();
  MapperOptions features_only;  // the state's bookkeeping, not accuracy: quick frames suffice
  features_only.photometric = false;
  features_only.corner_passes = 0;
  FrameMapper mapper(rig.setup, rig.map_at(home, 0.0, 1, 2), home, features_only);
  ASSERT_NE(mapper.process(rig.frame(rig.at({{"stage.x", 12.52}}), 2.0, 1, 2)).status, FrameStatus::lost);
  const FrameMapper::State saved = mapper.state();
  const GrayImage next = rig.frame(rig.at({{"stage.x", 12.56}}), 2.0, 2, 2);
  const FrameResult first = mapper.process(next);
  ASSERT_NE(first.status, FrameStatus::lost) << first.message;
  mapper.process(rig.frame(rig.at({{"stage.x", 12.9}}), 2.0, 3, 2));  // moves the state on
  mapper.restore(saved);
  const FrameResult again = mapper.process(next);
  EXPECT_EQ(again.status, first.status);
  EXPECT_EQ(again.joints, first.joints);
  EXPECT_EQ(again.inliers, first.inliers);
  EXPECT_EQ(again.dropped_at, first.dropped_at);
  EXPECT_EQ(mapper.configuration(), first.joints);
}

TEST(FrameMapper, AMovedCameraKeepsWhatTheFramesTaughtOfTheCamera) {
  const Rig rig;
  const Configuration home = rig.tree.home();
  MapperOptions o;
  o.response_learning_frames = 2;  // the response is learnt from two frames, then held
  FrameMapper mapper(rig.setup, rig.map_at(home), home, o);
  for (unsigned k = 1; k <= 2; ++k) {
    const FrameResult r = mapper.process(rig.frame(home, 2.0, k));
    ASSERT_NE(r.status, FrameStatus::lost) << r.message;
    ASSERT_TRUE(r.response_fitted);
  }
  semtwin::Setup moved = rig.setup;  // a registration's correction: the camera 50 um aside
  Eigen::Isometry3d correction = Eigen::Isometry3d::Identity();
  correction.translation() = Eigen::Vector3d(0.05, 0, 0);
  moved.camera.body_from_camera = moved.camera.body_from_camera * correction;
  const geometry::Pose before = mapper.kinematic_pose(home);
  mapper.move_camera(moved, home);
  EXPECT_EQ(mapper.configuration(), home);
  // The marker, seen from the moved camera, sits 50 um the other way.
  EXPECT_NEAR((mapper.kinematic_pose(home).t - before.t - Eigen::Vector3d(-0.05, 0, 0)).norm(), 0, 1e-9);
  const GrayImage next = rig.frame(home, 2.0, 3);
  const FrameResult held = mapper.process(next);
  ASSERT_NE(held.status, FrameStatus::lost) << held.message;
  EXPECT_FALSE(held.response_fitted);  // the response learnt before the move is the camera's still
  FrameMapper fresh(moved, rig.map_at(home), home, o);
  EXPECT_TRUE(fresh.process(next).response_fitted);  // a new mapper would learn it again
}

TEST(FrameMapper, AHeldResponseIsNotFittedAgainUntilReleased) {
  const Rig rig;
  const Configuration home = rig.tree.home();
  FrameMapper mapper(rig.setup, rig.map_at(home), home);  // learning: every one of the first frames fitted
  const FrameResult first = mapper.process(rig.frame(home, 2.0, 1));
  ASSERT_NE(first.status, FrameStatus::lost) << first.message;
  ASSERT_TRUE(first.response_fitted);
  const double learnt = mapper.response_exponent();
  EXPECT_DOUBLE_EQ(learnt, first.frame_response_exponent);  // the first fit is the estimate
  mapper.hold_response(true);
  for (unsigned k = 2; k <= 4; ++k) {
    const FrameResult r = mapper.process(rig.frame(home, 2.0, k));
    ASSERT_NE(r.status, FrameStatus::lost) << r.message;
    EXPECT_FALSE(r.response_fitted) << k;
    EXPECT_DOUBLE_EQ(r.frame_response_exponent, learnt) << k;  // aligned with the held exponent
  }
  EXPECT_DOUBLE_EQ(mapper.response_exponent(), learnt);
  mapper.hold_response(false);  // still within the learning frames: fitted again
  EXPECT_TRUE(mapper.process(rig.frame(home, 2.0, 5)).response_fitted);
}

}  // namespace
}  // namespace semtwin::mapping
