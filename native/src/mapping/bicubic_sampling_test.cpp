#include "mapping/bicubic_sampling.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace semtwin::mapping::photometric {
namespace {

// An image of f on the pixel grid (pixel centres at integers).
template <typename F>
cv::Mat image_of(int w, int h, F f) {
  cv::Mat image(h, w, CV_32F);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) image.at<float>(y, x) = static_cast<float>(f(x, y));
  return image;
}

TEST(BicubicSampling, ReproducesAQuadraticAndItsGradientExactly) {
  // Keys' kernel is third-order: polynomials up to degree 2 (and their products across the
  // axes) are interpolated without error, so the surface and its slopes are the quadratic's own.
  auto f = [](double x, double y) { return 0.3 + 0.02 * x - 0.01 * y + 0.003 * x * x - 0.002 * x * y + 0.001 * y * y; };
  auto fx = [](double x, double y) { return 0.02 + 0.006 * x - 0.002 * y; };
  auto fy = [](double x, double y) { return -0.01 - 0.002 * x + 0.002 * y; };
  const cv::Mat image = image_of(16, 12, f);
  for (double y = 1.0; y < 9.9; y += 0.37)
    for (double x = 1.0; x < 13.9; x += 0.29) {
      float v = -1, gx = -1, gy = -1, plain = -1;
      ASSERT_TRUE(sample_with_gradient(image, x, y, v, gx, gy)) << x << ", " << y;
      ASSERT_TRUE(sample(image, x, y, plain));
      EXPECT_NEAR(v, f(x, y), 5e-6) << x << ", " << y;
      EXPECT_EQ(v, plain);  // one surface, read two ways
      EXPECT_NEAR(gx, fx(x, y), 5e-6) << x << ", " << y;
      EXPECT_NEAR(gy, fy(x, y), 5e-6) << x << ", " << y;
    }
}

TEST(BicubicSampling, AtThePixelsItIsThePixel) {
  const cv::Mat image = image_of(8, 8, [](int x, int y) { return std::sin(1.7 * x) * std::cos(0.9 * y); });
  for (int y = 1; y < 6; ++y)
    for (int x = 1; x < 6; ++x) {
      float v = 0;
      ASSERT_TRUE(sample(image, x, y, v));
      EXPECT_FLOAT_EQ(v, image.at<float>(y, x));
    }
}

TEST(BicubicSampling, ItsGradientIsTheSurfacesSlope) {
  // A smooth image that no cubic reproduces: the gradient must still be the slope of the
  // interpolated surface, as central differences of `sample` measure it.
  const cv::Mat image =
      image_of(32, 32, [](double x, double y) { return 0.5 + 0.4 * std::sin(0.35 * x + 0.1 * y) * std::cos(0.27 * y); });
  const double h = 1e-2;
  for (double y = 2.13; y < 28; y += 1.71)
    for (double x = 2.07; x < 28; x += 1.53) {
      float v, gx, gy, xp, xm, yp, ym;
      ASSERT_TRUE(sample_with_gradient(image, x, y, v, gx, gy));
      ASSERT_TRUE(sample(image, x + h, y, xp) && sample(image, x - h, y, xm));
      ASSERT_TRUE(sample(image, x, y + h, yp) && sample(image, x, y - h, ym));
      EXPECT_NEAR(gx, (xp - xm) / (2 * h), 2e-4) << x << ", " << y;
      EXPECT_NEAR(gy, (yp - ym) / (2 * h), 2e-4) << x << ", " << y;
    }
}

TEST(BicubicSampling, RefusesWhereTheSupportLeavesTheImage) {
  const cv::Mat image = image_of(10, 8, [](int x, int y) { return x + y; });
  float v = 42, gx = 42, gy = 42;
  // The 4x4 support of (x, y) is floor(x) - 1 .. floor(x) + 2.
  for (const auto& [x, y] : {std::pair{0.99, 3.0}, {3.0, 0.5}, {8.0, 3.0}, {3.0, 6.0}, {-2.0, -2.0}}) {
    EXPECT_FALSE(in_support(image, x, y)) << x << ", " << y;
    EXPECT_FALSE(sample(image, x, y, v));
    EXPECT_FALSE(sample_with_gradient(image, x, y, v, gx, gy));
  }
  // Nothing written.
  EXPECT_EQ(v, 42);
  EXPECT_EQ(gx, 42);
  EXPECT_EQ(gy, 42);
  EXPECT_TRUE(in_support(image, 1.0, 1.0));
  EXPECT_TRUE(in_support(image, 7.99, 5.99));
}

}  // namespace
}  // namespace semtwin::mapping::photometric
