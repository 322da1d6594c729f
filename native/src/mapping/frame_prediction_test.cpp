#include "mapping/frame_prediction.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "mapping/test_drawing.hpp"

namespace semtwin::mapping {
namespace {

TEST(PredictedOutline, HullsEveryCornerAndIsEmptyBehindTheCamera) {
  const testing::DrawnRig rig;
  const geometry::Pose pose = rig.camera_from_marker(rig.tree.home());
  const std::vector<Eigen::Vector2d> outline = predicted_outline(rig.marker, rig.camera, pose);
  ASSERT_GE(outline.size(), 4u);
  std::vector<cv::Point2f> polygon;
  for (const Eigen::Vector2d& p : outline) polygon.emplace_back(float(p.x()), float(p.y()));
  for (const Eigen::Vector3d& corner : rig.marker.corners()) {
    const Eigen::Vector3d c = pose * corner;
    const Eigen::Vector2d px = rig.camera.pixel(Eigen::Vector2d(c.x() / c.z(), c.y() / c.z()));
    EXPECT_GE(cv::pointPolygonTest(polygon, cv::Point2f(float(px.x()), float(px.y())), true), -1e-3);
  }
  geometry::Pose behind = pose;
  behind.t.z() = -behind.t.z();
  EXPECT_TRUE(predicted_outline(rig.marker, rig.camera, behind).empty());
}

TEST(SearchRegion, GrowsTheOutlinesBoxAndClipsItToTheFrame) {
  const std::vector<Eigen::Vector2d> outline{{100.2, 100.5}, {200.0, 100.0}, {199.5, 150.7}};
  const Region r = search_region(outline, 10, 604, 576);
  EXPECT_EQ(r.x, 90);
  EXPECT_EQ(r.y, 90);
  EXPECT_EQ(r.width, 120);   // ceil(210.0) - 90
  EXPECT_EQ(r.height, 71);   // ceil(160.7) - 90
  const Region clipped = search_region({{5, 5}, {60, 5}, {60, 60}}, 10, 604, 576);
  EXPECT_EQ(clipped.x, 0);
  EXPECT_EQ(clipped.y, 0);
  EXPECT_EQ(clipped.width, 70);
  // Nearly all of it off the frame, or nothing predicted: the whole frame is searched.
  EXPECT_TRUE(search_region({{590, 10}, {700, 10}, {700, 100}}, 5, 604, 576).empty());
  EXPECT_TRUE(search_region({}, 10, 604, 576).empty());
}

TEST(PredictedPixels, ProjectThePointsAndMarkThoseBehindTheCamera) {
  const testing::DrawnRig rig;
  const geometry::Pose pose{Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 100)};
  const std::vector<MapPoint> points{{Eigen::Vector3d(0, 0, 0), 0}, {Eigen::Vector3d(1, 0, 0), 0},
                                     {Eigen::Vector3d(0, 0, -150), 0}};
  const Eigen::Matrix2Xd px = predicted_pixels(points, rig.camera, pose);
  EXPECT_NEAR(px(0, 0), rig.camera.cx, 1e-9);
  EXPECT_NEAR(px(1, 0), rig.camera.cy, 1e-9);
  EXPECT_NEAR(px(0, 1) - px(0, 0), rig.camera.fx / 100, 1e-9);
  EXPECT_TRUE(std::isnan(px(0, 2)));

  Feature f;
  f.x = px(0, 1) + 3;
  f.y = px(1, 1) + 4;  // 5 px from the second point
  EXPECT_TRUE(near_any(px, f, 5.0));
  EXPECT_FALSE(near_any(px, f, 4.9));
  EXPECT_FALSE(near_any(Eigen::Matrix2Xd(2, 0), f, 100));
}

}  // namespace
}  // namespace semtwin::mapping
