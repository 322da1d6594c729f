#include "mapping/frame_prediction.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

namespace semtwin::mapping {

std::vector<Eigen::Vector2d> predicted_outline(const MarkerModel& marker, const geometry::Camera& camera,
                                               const geometry::Pose& camera_from_marker) {
  std::vector<cv::Point2f> projected;
  for (const Eigen::Vector3d& corner : marker.corners()) {
    const Eigen::Vector3d c = camera_from_marker * corner;
    if (c.z() <= 0) return {};
    const Eigen::Vector2d px = camera.pixel(Eigen::Vector2d(c.x() / c.z(), c.y() / c.z()));
    projected.emplace_back(float(px.x()), float(px.y()));
  }
  std::vector<cv::Point2f> hull;
  cv::convexHull(projected, hull);
  std::vector<Eigen::Vector2d> out;
  for (const cv::Point2f& p : hull) out.emplace_back(p.x, p.y);
  return out;
}

Region search_region(const std::vector<Eigen::Vector2d>& outline, double margin_px, int width, int height) {
  if (outline.empty()) return {};
  double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
  for (const Eigen::Vector2d& p : outline)
    x0 = std::min(x0, p.x()), y0 = std::min(y0, p.y()), x1 = std::max(x1, p.x()), y1 = std::max(y1, p.y());
  const int rx0 = std::clamp(int(std::floor(x0 - margin_px)), 0, width);
  const int ry0 = std::clamp(int(std::floor(y0 - margin_px)), 0, height);
  const int rx1 = std::clamp(int(std::ceil(x1 + margin_px)), 0, width);
  const int ry1 = std::clamp(int(std::ceil(y1 + margin_px)), 0, height);
  if (rx1 - rx0 < 32 || ry1 - ry0 < 32) return {};  // the prediction leaves the image
  return {rx0, ry0, rx1 - rx0, ry1 - ry0};
}

Eigen::Matrix2Xd predicted_pixels(const std::vector<MapPoint>& points, const geometry::Camera& camera,
                                  const geometry::Pose& camera_from_marker) {
  Eigen::Matrix2Xd px(2, points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d c = camera_from_marker * points[i].marker_xyz;
    px.col(i) = c.z() > 0 ? camera.pixel(Eigen::Vector2d(c.x() / c.z(), c.y() / c.z()))
                          : Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  return px;
}

bool near_any(const Eigen::Matrix2Xd& predicted_px, const Feature& f, double radius_px) {
  const double r2 = radius_px * radius_px;
  for (Eigen::Index k = 0; k < predicted_px.cols(); ++k) {
    const double dx = f.x - predicted_px(0, k), dy = f.y - predicted_px(1, k);
    if (dx * dx + dy * dy <= r2) return true;
  }
  return false;
}

}  // namespace semtwin::mapping
