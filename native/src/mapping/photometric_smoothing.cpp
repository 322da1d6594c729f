#include "mapping/photometric_smoothing.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace semtwin::mapping::photometric {

cv::Mat smoothed(const cv::Mat& linear, double sigma) {
  cv::Mat out;
  cv::GaussianBlur(linear, out, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
  return out;
}

void corrected_frame(const cv::Mat& linear, double e, double sigma, cv::Mat& image, cv::Mat& slope) {
  cv::Mat corrected(linear.size(), CV_32F), derivative(linear.size(), CV_32F);
  for (int y = 0; y < linear.rows; ++y) {
    const float* v = linear.ptr<float>(y);
    float* c = corrected.ptr<float>(y);
    float* d = derivative.ptr<float>(y);
    for (int x = 0; x < linear.cols; ++x) {
      const float value = std::max(v[x], kDarkest), log_value = std::log(value);
      c[x] = e == 0 ? value : std::exp(static_cast<float>(1 + e) * log_value);
      d[x] = c[x] * log_value;
    }
  }
  image = smoothed(corrected, sigma);
  slope = smoothed(derivative, sigma);
}

}  // namespace semtwin::mapping::photometric
