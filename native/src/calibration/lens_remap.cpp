#include "calibration/lens_remap.hpp"

#include <opencv2/imgproc.hpp>

#include "core/error.hpp"

namespace semtwin::calibration {
namespace {

void check(const cv::Mat& image, const char* what) {
  if (image.empty()) throw InvalidInput(std::string(what) + ": empty image");
  if (image.dims != 2) throw InvalidInput(std::string(what) + ": expected a 2-D image");
}

template <typename Map>
cv::Mat remapped(const cv::Mat& image, Map source_of, Resampling resampling) {
  cv::Mat map_x(image.size(), CV_32F), map_y(image.size(), CV_32F);
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) {
      const Eigen::Vector2d s = source_of(Eigen::Vector2d(x, y));
      map_x.at<float>(y, x) = static_cast<float>(s.x());
      map_y.at<float>(y, x) = static_cast<float>(s.y());
    }
  cv::Mat out;
  // OpenCV's remap samples at pixel centres on integers, as the camera model counts them.
  cv::remap(image, out, map_x, map_y, resampling == Resampling::linear ? cv::INTER_LINEAR : cv::INTER_NEAREST,
            cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}

}  // namespace

cv::Mat distort_image(const cv::Mat& pinhole, const geometry::Camera& camera, Resampling resampling) {
  check(pinhole, "distort_image");
  if (!camera.distortion.any()) return pinhole.clone();
  return remapped(pinhole, [&](const Eigen::Vector2d& p) { return camera.ideal_pixel(p); }, resampling);
}

cv::Mat undistort_image(const cv::Mat& frame, const geometry::Camera& camera, Resampling resampling) {
  check(frame, "undistort_image");
  if (!camera.distortion.any()) return frame.clone();
  return remapped(frame, [&](const Eigen::Vector2d& q) { return camera.pixel(camera.distort(camera.normalised(q))); },
                  resampling);
}

}  // namespace semtwin::calibration
