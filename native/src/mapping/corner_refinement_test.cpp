#include "mapping/corner_refinement.hpp"

#include <gtest/gtest.h>

#include "mapping/test_drawing.hpp"

namespace semtwin::mapping {
namespace {

CornerRefinementOptions corner_options(int passes) { return {passes, 8, 0.75, PatchAlignmentOptions{}}; }

TEST(RefineOnCorners, BringsAnOffsetPoseBackOntoTheDrawnCorners) {
  const testing::DrawnRig rig;
  static const ReferenceMap map = rig.map_at(rig.tree.home());
  const Configuration truth_q = rig.at({{"stage.x", 12.7}, {"stage.y", 12.4}});
  const geometry::Pose truth = rig.camera_from_marker(truth_q);
  geometry::RefinedPose start;
  start.pose = truth;
  start.pose.t += Eigen::Vector3d(0.03, -0.02, 0.0);  // about 0.5 px off in the image
  const CornerRefinement fine = refine_on_corners(map, rig.frame(truth_q, 1.0, 1, 4), rig.marker, rig.camera, start,
                                                  corner_options(2));
  ASSERT_GE(fine.corners, 8);
  EXPECT_EQ(fine.points.object.cols(), fine.corners);
  const auto lateral = [&](const geometry::Pose& p) { return (p.t - truth.t).head<2>().norm(); };
  EXPECT_LT(lateral(fine.refined.pose), 0.3 * lateral(start.pose));
}

TEST(RefineOnCorners, LeavesThePoseWithoutPassesOrWithoutTheMapsImage) {
  const testing::DrawnRig rig;
  ReferenceMap map = rig.map_at(rig.tree.home());
  geometry::RefinedPose start;
  start.pose = rig.camera_from_marker(rig.tree.home());
  const GrayImage frame = rig.frame(rig.tree.home(), 1.0, 1, 1);  // never looked at
  EXPECT_EQ(refine_on_corners(map, frame, rig.marker, rig.camera, start, corner_options(0)).corners, 0);
  map.image = GrayImage();
  const CornerRefinement none = refine_on_corners(map, frame, rig.marker, rig.camera, start, corner_options(2));
  EXPECT_EQ(none.corners, 0);
  EXPECT_TRUE(none.refined.pose.t.isApprox(start.pose.t));
}

}  // namespace
}  // namespace semtwin::mapping
