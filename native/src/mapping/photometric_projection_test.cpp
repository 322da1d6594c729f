#include "mapping/photometric_projection.hpp"

#include <gtest/gtest.h>

#include <vector>

#include <opencv2/calib3d.hpp>

namespace semtwin::mapping::photometric {
namespace {

TEST(PhotometricProjection, IsTheMeasuredPixelOpenCVProjects) {
  geometry::Camera camera;
  camera.fx = 910, camera.fy = 905, camera.cx = 301.5, camera.cy = 287.25;
  camera.distortion = {-0.21, 0.09, 0.0013, -0.0008, -0.02};
  const cv::Matx33d K(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  const std::vector<double> d{-0.21, 0.09, 0.0013, -0.0008, -0.02};
  std::vector<cv::Point3d> points;
  for (double x = -20; x <= 20; x += 8)
    for (double y = -15; y <= 15; y += 6) points.emplace_back(x, y, 95 + 0.2 * x);
  std::vector<cv::Point2d> expected;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, d, expected);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d px = project(camera, Eigen::Vector3d(points[i].x, points[i].y, points[i].z));
    EXPECT_NEAR(px.x(), expected[i].x, 1e-9) << i;
    EXPECT_NEAR(px.y(), expected[i].y, 1e-9) << i;
  }
}

}  // namespace
}  // namespace semtwin::mapping::photometric
