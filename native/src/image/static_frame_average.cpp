#include "image/static_frame_average.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "core/error.hpp"
#include "image/linear_radiance.hpp"

namespace semtwin {

StaticFrameAverage::StaticFrameAverage(const StaticFrameAverageOptions& options) : options_(options) {
  if (options.max_frames < 1) throw InvalidInput("frame average: max_frames must be at least 1");
  if (!(options.change_sigmas > 0) || !(options.changed_fraction > 0 && options.changed_fraction < 1))
    throw InvalidInput("frame average: change_sigmas must be positive and changed_fraction in (0, 1)");
}

const GrayImage& StaticFrameAverage::push(const GrayImage& frame) {
  if (frame.empty()) throw InvalidInput("frame average: the frame is empty");
  restarted_ = false;
  const bool same_size = count_ > 0 && frame.width() == mean_.width() && frame.height() == mean_.height();
  if (same_size) {
    // The difference to the mean, averaged over 3x3: noise is independent from pixel to pixel and
    // drops by 3, while what moved differs coherently along its edges.
    const cv::Mat f(frame.height(), frame.width(), CV_32F, const_cast<float*>(frame.data()));
    const cv::Mat m(mean_.height(), mean_.width(), CV_32F, mean_.data());
    cv::Mat difference;
    cv::blur(f - m, difference, cv::Size(3, 3), cv::Point(-1, -1), cv::BORDER_REPLICATE);
    difference = cv::abs(difference);
    // Its noise from the median (robust to the few pixels that moved); the mean's own noise is
    // sigma / sqrt(count), hence the correction for the per-frame figure.
    const std::size_t n = difference.total();
    std::vector<float> sorted(difference.begin<float>(), difference.end<float>());
    std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
    const double spread = 1.4826 * sorted[n / 2];
    noise_ = std::max(3.0 * spread / std::sqrt(1.0 + 1.0 / count_), options_.min_noise);
    const double limit = options_.change_sigmas * std::max(spread, options_.min_noise / 3.0);
    const std::size_t changed = static_cast<std::size_t>(cv::countNonZero(difference > limit));
    if (changed > options_.changed_fraction * n) {
      restarted_ = true;
      count_ = 0;
    }
  }
  const bool linear = options_.response.kind == ToneResponse::Kind::linear;
  if (count_ == 0 || !same_size) {
    mean_ = frame;
    count_ = 1;
    if (!linear) {
      const cv::Mat l = linearised(frame, options_.response);
      linear_.assign(l.begin<float>(), l.end<float>());
    }
    return mean_;
  }
  count_ = std::min(count_ + 1, options_.max_frames);
  const float weight = 1.0f / static_cast<float>(count_);
  float* m = mean_.data();
  const std::size_t n = static_cast<std::size_t>(frame.width()) * frame.height();
  if (linear) {
    const float* f = frame.data();
    for (std::size_t i = 0; i < n; ++i) m[i] += weight * (f[i] - m[i]);
    return mean_;
  }
  const cv::Mat l = linearised(frame, options_.response);
  const float* f = l.ptr<float>(0);  // continuous: linearised allocates the whole image
  for (std::size_t i = 0; i < n; ++i) {
    linear_[i] += weight * (f[i] - linear_[i]);
    m[i] = static_cast<float>(options_.response.to_encoded(linear_[i]));
  }
  return mean_;
}

}  // namespace semtwin
