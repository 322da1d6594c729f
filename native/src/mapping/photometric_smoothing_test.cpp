#include "mapping/photometric_smoothing.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace semtwin::mapping::photometric {
namespace {

// A vertical edge from `dark` to `bright` at x = w / 2, with a slow ramp along y.
cv::Mat edge(int w, int h, float dark, float bright) {
  cv::Mat image(h, w, CV_32F);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) image.at<float>(y, x) = (x < w / 2 ? dark : bright) * (1 + 0.002f * y);
  return image;
}

TEST(PhotometricSmoothing, IsAGaussianOfTheGivenSigma) {
  cv::Mat impulse = cv::Mat::zeros(41, 41, CV_32F);
  impulse.at<float>(20, 20) = 1;
  const double sigma = 1.7;
  const cv::Mat s = smoothed(impulse, sigma);
  double sum = 0, xx = 0, yy = 0;
  for (int y = 0; y < s.rows; ++y)
    for (int x = 0; x < s.cols; ++x) {
      const double v = s.at<float>(y, x);
      sum += v, xx += v * (x - 20) * (x - 20), yy += v * (y - 20) * (y - 20);
    }
  EXPECT_NEAR(sum, 1.0, 1e-5);
  EXPECT_NEAR(xx / sum, sigma * sigma, 0.05);
  EXPECT_NEAR(yy / sum, sigma * sigma, 0.05);
  // Replicated borders: a constant stays constant up to the edges.
  const cv::Mat flat = smoothed(cv::Mat(9, 9, CV_32F, cv::Scalar(0.25)), sigma);
  for (int y = 0; y < flat.rows; ++y)
    for (int x = 0; x < flat.cols; ++x) EXPECT_NEAR(flat.at<float>(y, x), 0.25f, 1e-6);
}

TEST(PhotometricSmoothing, WithoutAnExponentTheFrameIsTheFlooredFrameSmoothed) {
  cv::Mat linear = edge(24, 16, 0.1f, 0.7f);
  linear.at<float>(3, 3) = 0;  // darker than the floor
  cv::Mat image, slope;
  corrected_frame(linear, 0, 1.0, image, slope);
  const cv::Mat floored = cv::max(linear, kDarkest);
  const cv::Mat expected = smoothed(floored, 1.0);
  EXPECT_EQ(cv::norm(image, expected, cv::NORM_INF), 0.0);
  ASSERT_TRUE(cv::checkRange(slope));  // the floor keeps the logarithm finite
}

TEST(PhotometricSmoothing, TheSlopeIsTheImagesDerivativeInTheExponent) {
  const cv::Mat linear = edge(24, 16, 0.1f, 0.7f);
  const double e = 0.2, h = 1e-3;
  cv::Mat image, slope, up, down, unused;
  corrected_frame(linear, e, 1.0, image, slope);
  corrected_frame(linear, e + h, 1.0, up, unused);
  corrected_frame(linear, e - h, 1.0, down, unused);
  const cv::Mat difference = (up - down) / (2 * h);
  EXPECT_LT(cv::norm(slope, difference, cv::NORM_INF), 1e-3);
  EXPECT_GT(cv::norm(slope, cv::NORM_INF), 0.1);  // not trivially small
}

TEST(PhotometricSmoothing, TheExponentIsAppliedBeforeTheSmoothing) {
  // As the camera bent each pixel's radiance after its optics blurred it: on the flat parts the
  // order does not matter, across the edge it does.
  const cv::Mat linear = edge(24, 16, 0.1f, 0.7f);
  const double e = 0.5;
  cv::Mat image, slope, after;
  corrected_frame(linear, e, 1.0, image, slope);
  cv::pow(smoothed(linear, 1.0), 1 + e, after);
  EXPECT_NEAR(image.at<float>(8, 2), after.at<float>(8, 2), 1e-5);
  EXPECT_NEAR(image.at<float>(8, 2), std::pow(0.1 * (1 + 0.002 * 8), 1.5), 1e-5);
  EXPECT_GT(std::abs(image.at<float>(8, 12) - after.at<float>(8, 12)), 0.01);
}

}  // namespace
}  // namespace semtwin::mapping::photometric
