// The lens remap against OpenCV's projectPoints (an independent implementation of the same
// distortion model): small bright dots drawn at the ideal pinhole projections of 3-D points must,
// after distort_image, sit where projectPoints puts those points through the distorting lens, to
// 0.1 px; and undistort_image must bring a frame with dots at the distorted places back to the
// pinhole places.
#include "calibration/lens_remap.hpp"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace semtwin::calibration {
namespace {

constexpr double kTolerancePx = 0.1;

geometry::Camera camera() {
  Eigen::Matrix3d K;
  K << 1024.1, 0, 310.25, 0, 1020.4, 280.75, 0, 0, 1;
  return geometry::Camera::from_matrix(K, geometry::Distortion{-0.3, 0.12, 1e-3, -8e-4, 0.02});
}

// A grid of points 100 mm ahead, spread over the frame (out to its corners).
std::vector<cv::Point3d> points() {
  std::vector<cv::Point3d> out;
  for (double x = -25; x <= 25.01; x += 10)
    for (double y = -22; y <= 22.01; y += 11) out.emplace_back(x, y, 100);
  return out;
}

// Gaussian dots (sigma 1.2 px) centred on `at`, float image.
cv::Mat dots(const std::vector<cv::Point2d>& at, cv::Size size) {
  cv::Mat img = cv::Mat::zeros(size, CV_32F);
  for (const auto& c : at)
    for (int y = int(c.y) - 6; y <= int(c.y) + 6; ++y)
      for (int x = int(c.x) - 6; x <= int(c.x) + 6; ++x)
        if (x >= 0 && y >= 0 && x < size.width && y < size.height)
          img.at<float>(y, x) += float(std::exp(-((x - c.x) * (x - c.x) + (y - c.y) * (y - c.y)) / (2 * 1.44)));
  return img;
}

cv::Point2d centroid(const cv::Mat& img, const cv::Point2d& near) {
  double sw = 0, sx = 0, sy = 0;
  for (int y = int(near.y) - 8; y <= int(near.y) + 8; ++y)
    for (int x = int(near.x) - 8; x <= int(near.x) + 8; ++x) {
      if (x < 0 || y < 0 || x >= img.cols || y >= img.rows) continue;
      const double w = img.at<float>(y, x);
      if (w < 0.02) continue;
      sw += w, sx += w * x, sy += w * y;
    }
  return {sx / sw, sy / sw};
}

struct Projections {
  std::vector<cv::Point2d> ideal, distorted;
};

Projections project(const geometry::Camera& cam) {
  Projections p;
  cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  const auto& d = cam.distortion;
  cv::Mat dist = (cv::Mat_<double>(5, 1) << d.k1, d.k2, d.p1, d.p2, d.k3);
  const cv::Mat zero = cv::Mat::zeros(3, 1, CV_64F);
  cv::projectPoints(points(), zero, zero, K, cv::Mat(), p.ideal);
  cv::projectPoints(points(), zero, zero, K, dist, p.distorted);
  return p;
}

TEST(LensRemap, DistortedPinholeRenderPutsPointsWhereProjectPointsDoes) {
  const geometry::Camera cam = camera();
  const Projections p = project(cam);
  const cv::Mat out = distort_image(dots(p.ideal, {604, 576}), cam);
  double worst = 0, shift = 0;
  for (std::size_t i = 0; i < p.ideal.size(); ++i) {
    const cv::Point2d c = centroid(out, p.distorted[i]);
    worst = std::max(worst, cv::norm(c - p.distorted[i]));
    shift = std::max(shift, cv::norm(p.ideal[i] - p.distorted[i]));
  }
  std::printf("distort_image: worst %.3f px over %zu dots (the lens moves them up to %.1f px)\n", worst, p.ideal.size(),
              shift);
  EXPECT_LT(worst, kTolerancePx);
  EXPECT_GT(shift, 10.0);  // the test means something: the lens moves the corners' dots far
}

TEST(LensRemap, UndistortedFrameHasPointsAtTheirPinholeProjections) {
  const geometry::Camera cam = camera();
  const Projections p = project(cam);
  const cv::Mat out = undistort_image(dots(p.distorted, {604, 576}), cam);
  double worst = 0;
  for (std::size_t i = 0; i < p.ideal.size(); ++i) worst = std::max(worst, cv::norm(centroid(out, p.ideal[i]) - p.ideal[i]));
  std::printf("undistort_image: worst %.3f px\n", worst);
  EXPECT_LT(worst, kTolerancePx);
}

TEST(LensRemap, WithoutDistortionImagesAreUntouchedAndNearestKeepsLabels) {
  geometry::Camera pinhole = camera();
  pinhole.distortion = {};
  cv::Mat labels(50, 60, CV_8U);
  cv::randu(labels, 0, 5);
  EXPECT_EQ(cv::norm(distort_image(labels, pinhole), labels, cv::NORM_INF), 0);
  // Nearest resampling invents no label between two neighbours (linear would: 50 between 0 and 100).
  const cv::Mat spaced = labels * 50;
  const cv::Mat d = distort_image(spaced, camera(), Resampling::nearest);
  int between = 0;
  for (auto it = d.begin<std::uint8_t>(); it != d.end<std::uint8_t>(); ++it) between += *it % 50 != 0;
  EXPECT_EQ(between, 0);
  const cv::Mat l = distort_image(spaced, camera(), Resampling::linear);
  int linear_between = 0;
  for (auto it = l.begin<std::uint8_t>(); it != l.end<std::uint8_t>(); ++it) linear_between += *it % 50 != 0;
  EXPECT_GT(linear_between, 100);
}

}  // namespace
}  // namespace semtwin::calibration
